"""LIVE's perception beside mapped structure, on the simulator's calibration floor (not a bench world).

The HSR (default drift) sweeps the rooms of calibration/objects.yaml in coverage lanes; every scan is
classified (LTF / STF / DF) from the drifting estimate and fed to a region tracker with the default
parameters. An object counts as found when an offered region lies within 0.5 m of its outline; an offered
region farther than 0.6 m from every unmapped object is a false one (drift, jambs, corners).
Prints per object the fraction of runs that found it, false regions per run; last line ``objects_found``.
Usage: python benchmarks/live_beside_walls.py [--runs 5]
"""

from __future__ import annotations

import argparse
import time

import numpy as np
from live_bt_sim.calibration import OBJECTS, drive, lane_goals, robot

from live_bt.geometry import Pose2D
from live_bt.perception.feature_classifier import FeatureClassifier
from live_bt.perception.region_tracker import RegionParams, RegionTracker
from live_bt.world.loader import load_world

ROOMS = (0, 1, 2, 4)


def outline_distance(xy: np.ndarray, polygon: np.ndarray) -> float:
    """Distance from a point to a polygon's outline (0 inside)."""
    a, b = polygon, np.roll(polygon, -1, axis=0)
    e = b - a
    t = np.clip(np.einsum("ij,ij->i", xy - a, e) / np.einsum("ij,ij->i", e, e), 0.0, 1.0)
    d = np.hypot(*(a + t[:, None] * e - xy).T).min()
    inside = _inside(xy, polygon)
    return 0.0 if inside else float(d)


def _inside(xy, poly) -> bool:
    x, y = xy
    c = False
    for (x1, y1), (x2, y2) in zip(poly, np.roll(poly, -1, axis=0)):
        if (y1 > y) != (y2 > y) and x < (x2 - x1) * (y - y1) / (y2 - y1) + x1:
            c = not c
    return c


def trial(world, seed: int, classifier_params=None, region_params=None) -> dict:
    r, sim, clock = robot(world, "hsr", seed, Pose2D(1.0, 7.0, 0.0), active_targets=[])
    classifier = FeatureClassifier(world.map, classifier_params)
    tracker = RegionTracker(region_params)
    last = [None]
    offered: dict[str, tuple[float, float]] = {}
    cpu = [0.0]

    def perceive(now: float) -> None:
        scan = r.scan()
        if scan is None or scan.stamp == last[0]:
            return
        last[0] = scan.stamp
        t0 = time.process_time()
        c = classifier.classify(scan, r.pose().pose)
        for reg in tracker.update(c, None, now):
            offered[reg.id] = (reg.x, reg.y)
        cpu[0] += time.process_time() - t0

    drive(r, sim, clock, lane_goals(ROOMS), step=0.1, on_step=perceive)
    objects = {ob.name: ob.polygon for ob in world.clutter}
    found = {name: any(outline_distance(np.array(xy), poly) <= 0.5 for xy in offered.values())
             for name, poly in objects.items()}
    false = sum(all(outline_distance(np.array(xy), poly) > 0.6 for poly in objects.values())
                for xy in offered.values())
    return {"found": found, "false": false, "scans_cpu": cpu[0]}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=5)
    ap.add_argument("--ltf-distance", type=float, default=None, help="RegionParams.ltf_distance (m) to try")
    args = ap.parse_args()
    world = load_world(OBJECTS)
    regions = None if args.ltf_distance is None else RegionParams(ltf_distance=args.ltf_distance)
    res = [trial(world, seed, region_params=regions) for seed in range(args.runs)]
    names = list(res[0]["found"])
    for name in names:
        print(f"{name:>22}: found in {sum(x['found'][name] for x in res)}/{len(res)} runs")
    print(f"false regions per run: median {np.median([x['false'] for x in res]):.0f} "
          f"(max {max(x['false'] for x in res)}); "
          f"perception CPU per run {np.median([x['scans_cpu'] for x in res]):.1f} s")
    total = sum(sum(x["found"].values()) for x in res)
    print(f"objects_found: {100 * total / (len(res) * len(names)):.0f} %")


if __name__ == "__main__":
    main()
