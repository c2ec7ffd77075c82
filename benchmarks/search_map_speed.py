"""Search-map speed: one FoV update (lidar rectangle, camera triangle) and the entropy, medians.

On the shipped 20 m x 30 m apartment at 0.05 m (about 240,000 cells), FoVs at random free poses,
line of sight clipped by the apartment's static segments. Goal: 1 ms per update and per entropy.
Also timed: the lidar update with the scan's 1081 returns as hits (occupied + occluding).
The last line is the median thread CPU time (a busy shared machine does not inflate it).
Usage: python benchmarks/search_map_speed.py [--n 400] [--seed 0]
"""

from __future__ import annotations

import argparse
import math
import statistics
import time

import numpy as np

from live_bt.fov import camera_triangle, lidar_rectangle
from live_bt.geometry import Pose2D
from live_bt.maps.raycast import RayCaster
from live_bt.robot import CameraModel, LidarModel
from live_bt.team.search_map import SearchMap
from live_bt.world.loader import load_world, shipped_world


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--n", type=int, default=400, help="timed updates per FoV kind")
    ap.add_argument("--seed", type=int, default=0)
    args = ap.parse_args()
    world = load_world(shipped_world("apartment"))
    grid = world.static_grid(0.05)
    lidar, camera = LidarModel(), CameraModel()
    rng = np.random.default_rng(args.seed)
    free = np.argwhere(grid.data == 0)

    def random_pose() -> Pose2D:
        r, c = free[rng.integers(len(free))]
        return Pose2D(grid.origin.x + (c + 0.5) * grid.resolution, grid.origin.y + (r + 0.5) * grid.resolution,
                      rng.uniform(-math.pi, math.pi))

    sm = SearchMap(grid, los_segments=world.map)
    sm.update(lidar_rectangle(random_pose(), lidar.costmap_half_width, lidar.costmap_forward))  # compile
    sm.update(camera_triangle(random_pose(), camera.hfov, camera.max_range))
    sm.entropy_exact()
    print(f"map {world.name}: {grid.data.shape[1]} x {grid.data.shape[0]} cells = {grid.data.size} at "
          f"{grid.resolution} m, {len(world.map.segments)} LOS segments")
    caster = RayCaster(world.map.segments)
    beams = np.linspace(-lidar.fov / 2, lidar.fov / 2, lidar.beams)

    def scan_points(pose: Pose2D) -> np.ndarray:
        r, idx = caster.cast(pose.x, pose.y, pose.yaw + beams, lidar.range_min, lidar.range_max)
        a = pose.yaw + beams[idx >= 0]
        return np.column_stack([pose.x + r[idx >= 0] * np.cos(a), pose.y + r[idx >= 0] * np.sin(a)])

    results = {}
    for kind in ("lidar", "camera", "lidar+hits"):
        times, cpu, cells = [], [], []
        for _ in range(args.n):
            pose = random_pose()
            fov = (camera_triangle(pose, camera.hfov, camera.max_range) if kind == "camera"
                   else lidar_rectangle(pose, lidar.costmap_half_width, lidar.costmap_forward))
            hits = scan_points(pose) if kind == "lidar+hits" else None
            c0, t0 = time.thread_time(), time.perf_counter()
            cells.append(sm.update(fov, hits=hits))
            times.append(time.perf_counter() - t0)
            cpu.append(time.thread_time() - c0)
        results[kind] = statistics.median(cpu) * 1e3
        print(f"{kind} FoV update: median {statistics.median(times) * 1e3:.3f} ms wall, {results[kind]:.3f} ms "
              f"CPU, p90 wall {np.percentile(times, 90) * 1e3:.3f} ms, median {int(statistics.median(cells))} "
              f"cells seen")
    ent = []
    for _ in range(args.n):
        t0 = time.perf_counter()
        sm.entropy()
        ent.append(time.perf_counter() - t0)
    full = []
    for _ in range(50):
        t0 = time.perf_counter()
        sm.entropy_exact()
        full.append(time.perf_counter() - t0)
    print(f"entropy (incremental): median {statistics.median(ent) * 1e3:.4f} ms; recomputed over all cells: "
          f"median {statistics.median(full) * 1e3:.3f} ms; |difference| "
          f"{abs(sm.entropy() - sm.entropy_exact()):.2e} nats")
    # CPU time of this thread: what one core spends, whatever else the shared machine is running
    print(f"search_map_fov_update (CPU time, median, slower of lidar / camera): "
          f"{max(results['lidar'], results['camera']):.3f} ms")


if __name__ == "__main__":
    main()
