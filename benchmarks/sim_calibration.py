"""The simulator's navigation calibration on its own calibration floor (not a bench world).

Scenarios (plugins/sim/live_bt_sim/calibration/world.yaml, a 24 m x 14 m office floor drawn for this):
- ``random``: the default HSR drives seeded random goals 2-10 m apart until it has covered L m or bumped;
- ``lanes``: the HSR sweeps each room in coverage lanes 1 m apart whose ends lie 0.5 m from the walls, the
  waypoint layout that made the HSR drive into walls on other buildings;
- ``corridor``: each robot drives the 2 m corridor end to end past an unmapped target and a box standing in it.
References: no contact with an obstacle the lidar sees in time (what a Nav2 / move_base local costmap gives);
the paper's HSR Navigation Failures in 16.7 % of Visual CPP trials on paths of about 35 m, of which contact
is one cause. Prints bump rates, bumps per 100 m, goal outcomes; last line ``hsr_bumps_per_100m``.
Usage: python benchmarks/sim_calibration.py [--runs 20] [--lengths 20 40 60]
"""

from __future__ import annotations

import argparse
from collections import Counter
from pathlib import Path

import numpy as np
import live_bt_sim
from live_bt_sim.models import default_model
from live_bt_sim.plugin import create

from live_bt.clock import SimClock
from live_bt.geometry import Pose2D
from live_bt.robot import PluginContext
from live_bt.world.world_file import load_world

WORLD = Path(live_bt_sim.__file__).parent / "calibration" / "world.yaml"


def robot(world, kind: str, seed: int, start: Pose2D):
    clock = SimClock()
    ctx = PluginContext(clock=clock, world=world, seed=seed)
    r = create(kind, default_model(kind), {"start": [start.x, start.y, start.yaw], "people": False}, ctx)
    return r, ctx.shared["sim_world"], clock


def drive(r, sim, clock, goals, length=np.inf, limit=3000.0) -> dict:
    """Send goals in turn until they run out, ``length`` m are driven, the robot fails or time runs out."""
    outcomes: Counter = Counter()
    it = iter(goals)
    h = None
    while sim.truth.distance(r.name) < length and clock.now() < limit and r.healthy():
        if h is None or h.status.done:
            if h is not None:
                outcomes[h.status.value if h.reason is None else h.reason.value] += 1
            g = next(it, None)
            if g is None:
                break
            h = r.navigate(g)
        clock.advance(0.5)
    if h is not None and not h.status.done:
        outcomes["unfinished"] += 1
    return {"bumped": bool(sim.truth.events_of(r.name, "bumped")), "distance": sim.truth.distance(r.name),
            "outcomes": outcomes}


def random_goals(r, rng):
    cells = np.argwhere(r.navgrid.free)
    while True:
        e = r.pose().pose
        for _ in range(100):
            c = cells[rng.integers(len(cells))]
            xy = r.navgrid.cell_to_world([c[0]], [c[1]])[0]
            if 2.0 < np.hypot(*(xy - (e.x, e.y))) < 10.0 and r.navgrid.reachable((e.x, e.y), xy):
                break
        yield Pose2D(float(xy[0]), float(xy[1]), 0.0)


def lane_goals():
    """Boustrophedon lanes in every room, ends 0.5 m from the room's side walls, via the doors."""
    for k in range(4):
        for north in (False, True):
            x0 = 6.0 * k
            door_y = 8.0 if north else 6.0
            inside = 1.0 if north else -1.0
            yield Pose2D(x0 + 3.0, door_y - 0.8 * inside * -1, 0.0)      # in front of the door, corridor side
            ys = np.arange(9.5, 13.0, 1.0) if north else np.arange(4.5, 1.0, -1.0)
            for j, y in enumerate(ys):
                a, b = (x0 + 0.5 + 0.25, x0 + 6.0 - 0.5 - 0.25)
                xs = (a, b) if j % 2 == 0 else (b, a)
                for x in xs:
                    yield Pose2D(float(x), float(y), 0.0 if x == b else np.pi)
            yield Pose2D(x0 + 3.0, door_y + 0.8 * inside, 0.0)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--lengths", type=float, nargs="+", default=[20.0, 40.0, 60.0])
    ap.add_argument("--runs", type=int, default=20)
    args = ap.parse_args()
    world = load_world(WORLD)
    starts = [Pose2D(1.0, 6.7, 0.0), Pose2D(9.0, 11.0, -1.57), Pose2D(21.0, 3.0, 1.57)]
    total_bumps, total_m = 0, 0.0
    for length in args.lengths:
        res = []
        for seed in range(args.runs):
            r, sim, clock = robot(world, "hsr", seed, starts[seed % len(starts)])
            res.append(drive(r, sim, clock, random_goals(r, np.random.default_rng(seed + 1000)), length))
        bumps = sum(x["bumped"] for x in res)
        dist = sum(x["distance"] for x in res)
        total_bumps, total_m = total_bumps + bumps, total_m + dist
        print(f"random L = {length:.0f} m: {bumps}/{len(res)} runs bumped ({100 * bumps / len(res):.0f} %); "
              f"{100 * bumps / dist:.2f} bumps per 100 m")
    res = []
    for seed in range(args.runs):
        r, sim, clock = robot(world, "hsr", seed, Pose2D(1.0, 7.0, 0.0))
        res.append(drive(r, sim, clock, lane_goals()))
    bumps, dist = sum(x["bumped"] for x in res), sum(x["distance"] for x in res)
    total_bumps, total_m = total_bumps + bumps, total_m + dist
    out = sum((x["outcomes"] for x in res), Counter())
    print(f"lanes: {bumps}/{len(res)} runs bumped over a median {np.median([x['distance'] for x in res]):.0f} m; "
          f"{100 * bumps / dist:.2f} bumps per 100 m; goals {dict(out)}")
    for kind in ("hsr", "a1"):
        res = []
        for seed in range(args.runs):
            r, sim, clock = robot(world, kind, seed, Pose2D(1.0, 7.0 + (0.3 if seed % 2 else -0.3), 0.0))
            goals = [Pose2D(8.0, 7.0, 0.0), Pose2D(15.0, 7.0, 0.0), Pose2D(23.0, 7.0, 0.0)]
            res.append(drive(r, sim, clock, goals))
        out = sum((x["outcomes"] for x in res), Counter())
        print(f"corridor {kind}: {sum(x['bumped'] for x in res)}/{len(res)} bumped; goals {dict(out)}")
    print(f"hsr_bumps_per_100m: {100 * total_bumps / max(total_m, 1e-9):.2f} bumps")


if __name__ == "__main__":
    main()
