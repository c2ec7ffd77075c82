"""Simulator speed: real-time factor of a two-robot apartment run shaped like a mission.

The HSR and the A1 with the shipped missions' models (missions/common/apartment_team.yaml: lidar 10 Hz
with 1081 / 541 beams, camera 5 Hz) start from the apartment's first initial condition and each drive
a sequence of seeded random goals in free space, replacing a goal when it ends, for ``--sim-seconds``
of sim time. E-stops and falls are switched off so both robots keep moving the whole time (a run
with a failed robot would be cheaper, not dearer). Every 0.1 s tick the consumer
reads pose, scan and detections of both robots as the executive would. The figure is sim time over
time on one core: the process's CPU time (single-threaded, so it is one core's time even when other
jobs share the machine; the wall-clock factor is printed too), median over ``--runs`` seeds.
Goal: >= 200x real time; stretch 1000x.
Usage: python benchmarks/sim_realtime.py [--sim-seconds 600] [--runs 3] [--profile]
"""

from __future__ import annotations

import argparse
import statistics
import time
from pathlib import Path

import numpy as np
import yaml
from live_bt_sim.plugin import SimRobotPlugin, get_world

from live_bt.clock import SimClock
from live_bt.geometry import Pose2D
from live_bt.robot import PluginContext, RobotModel
from live_bt.world.loader import load_world, shipped_world

TICK = 0.1
TEAM = Path(__file__).resolve().parents[1] / "missions" / "common" / "apartment_team.yaml"
KEEP_MOVING = {"estop_on_contact": False, "fall_hazard_per_m": 0.0}


def team_models() -> dict[str, RobotModel]:
    team = yaml.safe_load(TEAM.read_text())["team"]
    return {e["name"]: RobotModel.from_dict(e["model"]) for e in team}


def run(seed: int, sim_seconds: float) -> tuple[float, float, float, dict]:
    world = load_world(shipped_world("apartment"))
    clock = SimClock()
    ctx = PluginContext(clock=clock, world=world, seed=seed)
    robots = {name: SimRobotPlugin.create(name, model, dict(KEEP_MOVING), ctx) for name, model in team_models().items()}
    sim = get_world(ctx)
    rng = np.random.default_rng(seed)
    free = {n: np.argwhere(r.navgrid.free) for n, r in robots.items()}

    def new_goal(name: str):
        r = robots[name]
        cells = free[name]
        for _ in range(50):
            c = cells[rng.integers(len(cells))]
            xy = r.navgrid.cell_to_world([c[0]], [c[1]])[0]
            est = r.pose().pose
            if 3.0 < np.hypot(*(xy - (est.x, est.y))) < 12.0 and r.navgrid.reachable((est.x, est.y), xy):
                return r.navigate(Pose2D(float(xy[0]), float(xy[1]), float(rng.uniform(-np.pi, np.pi))))
        return None

    handles = {n: new_goal(n) for n in robots}
    goals = {n: 1 for n in robots}
    scans = 0
    t0, c0 = time.perf_counter(), time.process_time()
    while clock.now() < sim_seconds:
        clock.advance(TICK)
        for n, r in robots.items():
            r.pose()
            if r.scan() is not None:
                scans += 1
            r.detections()
            h = handles[n]
            if r.healthy() and (h is None or h.status.done):
                handles[n] = new_goal(n)
                goals[n] += 1
    wall, cpu = time.perf_counter() - t0, time.process_time() - c0
    info = {"goals": goals, "distance": {n: round(sim.truth.distance(n), 1) for n in robots},
            "failures": {n: r.failure() for n, r in robots.items()}, "steps": sim.steps}
    return clock.now(), wall, cpu, info


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--sim-seconds", type=float, default=600.0)
    ap.add_argument("--runs", type=int, default=3)
    ap.add_argument("--profile", action="store_true", help="cProfile one run instead")
    args = ap.parse_args()
    run(0, 5.0)  # compile / load the numba caches outside the timing
    if args.profile:
        import cProfile
        import pstats

        cProfile.runctx("run(0, s)", globals(), {"run": run, "s": args.sim_seconds}, "/tmp/sim_realtime.prof")
        pstats.Stats("/tmp/sim_realtime.prof").sort_stats("tottime").print_stats(25)
        return
    factors, wall_factors = [], []
    for seed in range(args.runs):
        sim_t, wall, cpu, info = run(seed, args.sim_seconds)
        factors.append(sim_t / cpu)
        wall_factors.append(sim_t / wall)
        print(f"seed {seed}: {sim_t:.0f} s sim in {cpu:.2f} s CPU ({wall:.2f} s wall) = {sim_t / cpu:.0f}x real time "
              f"per core ({sim_t / wall:.0f}x by the wall clock); {info}")
    print(f"wall-clock real-time factor (shared machine, other load included): {statistics.median(wall_factors):.0f} x")
    print(f"sim_realtime_factor: {statistics.median(factors):.0f} x")


if __name__ == "__main__":
    main()
