"""Visible fraction of every target location of a world (default: the shipped apartment).

The fraction of the robots' reachable free space from which a 4 m camera has line of sight to the
target; the difficulty labels of the world file should order easy > medium > hard.
Usage: python benchmarks/world_difficulty.py [world.yaml] [--repeat N]
"""

from __future__ import annotations

import argparse
import statistics
import time

from live_bt.visibility import VisibilityParams, location_visibility
from live_bt.world import load_world, shipped_world


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("world", nargs="?", default=None, help="world file (default: the shipped apartment)")
    ap.add_argument("--repeat", type=int, default=3, help="timed repetitions per location (median reported)")
    args = ap.parse_args()
    world = load_world(args.world or shipped_world("apartment"))
    params = VisibilityParams()
    location_visibility(world, next(iter(world.targets)), params)  # warm the compiled ray caster
    print(f"world {world.name}: {len(world.map.segments)} segments, camera range {params.camera_range} m, "
          f"robot radius {params.robot_radius} m, grid {params.resolution} m")
    times, by_difficulty = [], {}
    for name, t in world.targets.items():
        runs = []
        for _ in range(max(1, args.repeat)):
            t0 = time.perf_counter()
            vis = location_visibility(world, name, params)
            runs.append(time.perf_counter() - t0)
        times.append(statistics.median(runs))
        by_difficulty.setdefault(t.difficulty, []).append(vis.fraction)
        area = vis.seen_cells * params.resolution ** 2
        print(f"  {name:20s} {t.difficulty:7s} visible from {100 * vis.fraction:6.2f} % of reachable floor "
              f"({area:5.1f} m2)")
    for d in ("easy", "medium", "hard"):
        if d in by_difficulty:
            v = by_difficulty[d]
            print(f"{d}: min {100 * min(v):.2f} %  max {100 * max(v):.2f} %")
    print(f"visibility_time_per_location: {statistics.median(times):.3f} s")


if __name__ == "__main__":
    main()
