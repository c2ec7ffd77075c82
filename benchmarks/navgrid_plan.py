"""NavGrid speed: A* plans across the shipped apartment on the inflated 0.1 m grid, and a geodesic field.

Start and goal are drawn (seeded) from free cells at least 15 m apart; the HSR's inflation (0.28 m)
with the simulator's soft margin, as robots plan. Prints the median CPU time of a plan (the process's
CPU time: one core's share even when other jobs load the machine) and of a distance field.
Goal: a plan across the apartment in a few ms.
Usage: python benchmarks/navgrid_plan.py [--n 200] [--resolution 0.1]
"""

from __future__ import annotations

import argparse
import statistics
import time

import numpy as np

from live_bt.maps.navgrid import NavGrid
from live_bt.world.loader import load_world, shipped_world


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--n", type=int, default=200)
    ap.add_argument("--resolution", type=float, default=0.1)
    args = ap.parse_args()
    world = load_world(shipped_world("apartment"))
    grid = world.static_grid(args.resolution)
    t0 = time.perf_counter()
    ng = NavGrid(grid, 0.28, soft_margin=0.35, soft_weight=2.0)
    build = time.perf_counter() - t0
    rng = np.random.default_rng(0)
    cells = np.argwhere(ng.free)
    pts = ng.cell_to_world(cells[:, 0], cells[:, 1])
    ng.plan(pts[0], pts[-1])  # compile / load the kernels
    ng.distance_field(pts[0])
    plans, fields, lengths = [], [], []
    while len(plans) < args.n:
        a, b = pts[rng.integers(len(pts))], pts[rng.integers(len(pts))]
        if np.hypot(*(a - b)) < 15.0 or not ng.reachable(a, b):
            continue
        t = time.process_time()
        path = ng.plan(a, b)
        plans.append(time.process_time() - t)
        lengths.append(ng.path_length(path))
        if len(fields) < 20:
            t = time.process_time()
            ng.distance_field(a)
            fields.append(time.process_time() - t)
    print(f"grid {ng.height} x {ng.width} cells at {args.resolution} m, built in {build * 1e3:.1f} ms; "
          f"median path {statistics.median(lengths):.1f} m")
    print(f"distance field: {statistics.median(fields) * 1e3:.2f} ms median")
    print(f"navgrid_plan_time: {statistics.median(plans) * 1e3:.2f} ms")


if __name__ == "__main__":
    main()
