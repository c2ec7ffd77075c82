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

import numpy as np
from live_bt_sim.calibration import FLOOR, drive, lane_goals, random_goals, robot

from live_bt.geometry import Pose2D
from live_bt.world.loader import load_world


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--lengths", type=float, nargs="+", default=[20.0, 40.0, 60.0])
    ap.add_argument("--runs", type=int, default=20)
    args = ap.parse_args()
    world = load_world(FLOOR)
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
