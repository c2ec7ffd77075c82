"""HSR bump (Navigation Failure) rate against path length, the calibration figure of the sim's defaults.

The default HSR (default drift, detector, safety and navigation parameters) starts from the shipped
apartment's initial conditions (cycling through them) and drives seeded random goals 2-10 m apart
until it has covered ``L`` metres or bumped; the rate of runs that bumped is printed for each L.
The paper saw ~17 % HSR Navigation Failures on the Visual CPP paths, ~50 % longer than the others,
so the defaults aim at a minority of runs bumping on a ~40 m path, more on longer ones, never none.
Usage: python benchmarks/sim_bump_rate.py [--lengths 20 40 60] [--runs 60]
"""

from __future__ import annotations

import argparse

import numpy as np
from live_bt_sim.models import default_model
from live_bt_sim.plugin import SimRobotPlugin, get_world

from live_bt.clock import SimClock
from live_bt.geometry import Pose2D
from live_bt.robot import PluginContext
from live_bt.world.loader import load_world, shipped_world


def trial(world, seed: int, length: float) -> tuple[bool, float, float]:
    """(bumped, distance driven, largest localization error) of one run."""
    clock = SimClock()
    ctx = PluginContext(clock=clock, world=world, seed=seed)
    ic = seed % len(world.initial_conditions)
    r = SimRobotPlugin.create("hsr", default_model("hsr"), {"initial_condition": ic}, ctx)
    sim = get_world(ctx)
    rng = np.random.default_rng(seed + 1000)
    cells = np.argwhere(r.navgrid.free)
    h = None
    while sim.truth.distance("hsr") < length and clock.now() < 3000 and r.healthy():
        if h is None or h.status.done:
            e = r.pose().pose
            for _ in range(100):
                c = cells[rng.integers(len(cells))]
                xy = r.navgrid.cell_to_world([c[0]], [c[1]])[0]
                if 2.0 < np.hypot(*(xy - (e.x, e.y))) < 10.0 and r.navgrid.reachable((e.x, e.y), xy):
                    break
            h = r.navigate(Pose2D(float(xy[0]), float(xy[1]), 0.0))
        clock.advance(0.5)
    bumped = bool(sim.truth.events_of("hsr", "bumped"))
    return bumped, sim.truth.distance("hsr"), float(sim.truth.localization_error("hsr").max())


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--lengths", type=float, nargs="+", default=[20.0, 40.0, 60.0])
    ap.add_argument("--runs", type=int, default=60)
    args = ap.parse_args()
    world = load_world(shipped_world("apartment"))
    rates = {}
    for length in args.lengths:
        res = [trial(world, seed, length) for seed in range(args.runs)]
        rate = sum(b for b, _, _ in res) / len(res)
        rates[length] = rate
        err = float(np.median([e for _, _, e in res]))
        print(f"L = {length:.0f} m: {rate:.0%} of {len(res)} runs bumped; median largest localization error "
              f"{err:.2f} m")
    mid = args.lengths[len(args.lengths) // 2]
    print(f"hsr_bump_rate_{mid:.0f}m: {rates[mid] * 100:.0f} %")


if __name__ == "__main__":
    main()
