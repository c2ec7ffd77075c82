"""Classifier speed: classify one 1081-beam scan (LTF/STF/DF) and update the inspection regions, median.

On AHG_Apartment (../shared/data/amrl_maps) with scans simulated by ray casting the map plus a few
unmapped boxes, from poses along the map's navigation graph, 1 cm range noise, 0.5 s between scans.
Goal: 2 ms per scan on one core (the UST-20LX's 40 Hz leaves 25 ms); the last line is the median
thread CPU time, which a busy shared machine does not inflate (wall-clock figures are printed too).
Usage: python benchmarks/classifier_speed.py [--data DIR] [--n 300] [--seed 0]
"""

from __future__ import annotations

import argparse
import math
import statistics
import time
from pathlib import Path

import numpy as np

from live_bt.geometry import Pose2D
from live_bt.maps.convert import rasterize
from live_bt.maps.raycast import RayCaster
from live_bt.maps.vectormap import load_vectormap
from live_bt.perception.feature_classifier import FeatureClassifier
from live_bt.perception.region_tracker import RegionTracker
from live_bt.scan import LaserScan, beam_angles
from live_bt.team.search_map import SearchMap

DATA = Path(__file__).resolve().parents[1] / ".." / "shared" / "data"


def route(nav_path: Path, spacing: float) -> list[Pose2D]:
    rows = [[float(v) for v in line.split(",")] for line in nav_path.read_text().splitlines() if line.strip()]
    nodes = {int(r[0]): (r[1], r[2]) for r in rows if r[3] > 0}
    edges = sorted({tuple(sorted((int(r[0]), int(n)))) for r in rows for n in r[4:] if int(n) in nodes})
    out = []
    for a, b in edges:
        (x0, y0), (x1, y1) = nodes[a], nodes[b]
        yaw = math.atan2(y1 - y0, x1 - x0)
        n = max(2, int(math.hypot(x1 - x0, y1 - y0) / spacing))
        out += [Pose2D(x0 + (x1 - x0) * f, y0 + (y1 - y0) * f, yaw) for f in np.linspace(0, 1, n)]
    return out


def box_segments(x: float, y: float, yaw: float, length: float = 0.5, width: float = 0.35) -> np.ndarray:
    c, s = math.cos(yaw), math.sin(yaw)
    local = np.array([[-length / 2, -width / 2], [length / 2, -width / 2], [length / 2, width / 2],
                      [-length / 2, width / 2]]) @ np.array([[c, s], [-s, c]]) + [x, y]
    return np.column_stack([local, np.roll(local, -1, axis=0)])


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--data", type=Path, default=DATA, help="the shared data folder")
    ap.add_argument("--n", type=int, default=300, help="timed scans")
    ap.add_argument("--seed", type=int, default=0)
    args = ap.parse_args()
    maps = args.data / "amrl_maps"
    vmap = load_vectormap(maps / "AHG_Apartment.vectormap.txt")
    poses = route(maps / "AHG_Apartment.navigation.txt", 0.5)
    rng = np.random.default_rng(args.seed)
    boxes = [box_segments(p.x + 1.5 * math.cos(p.yaw), p.y + 1.5 * math.sin(p.yaw), rng.uniform(0, 3))
             for p in (poses[i] for i in rng.choice(len(poses), 6, replace=False))]
    world = RayCaster(np.vstack([vmap.segments, *boxes]))
    a0, inc = beam_angles(math.radians(270), 1081)
    angles = a0 + inc * np.arange(1081)

    def scan_at(pose: Pose2D, stamp: float) -> LaserScan:
        r, idx = world.cast(pose.x, pose.y, pose.yaw + angles, 0.05, 20.0)
        r = np.where(idx >= 0, r + rng.normal(0, 0.01, len(r)), 20.0)
        return LaserScan(a0, inc, 0.05, 20.0, r.astype(np.float32), stamp=stamp)

    scans = [(scan_at(p, 0.5 * k), p) for k, p in enumerate(poses[: args.n + 5])]
    search_map = SearchMap(rasterize(vmap, 0.05), los_segments=vmap)
    classifier, regions = FeatureClassifier(vmap), RegionTracker()
    for scan, pose in scans[:5]:  # warm up (compiled kernels, first KD-tree)
        regions.update(classifier.classify(scan, pose), search_map.camera_seen_at, scan.stamp)
    total, classify_only, cpu, valid = [], [], [], []
    for scan, pose in scans[5:]:
        c0, t0 = time.thread_time(), time.perf_counter()
        c = classifier.classify(scan, pose)
        t1 = time.perf_counter()
        regions.update(c, search_map.camera_seen_at, scan.stamp)
        t2, c2 = time.perf_counter(), time.thread_time()
        total.append(t2 - t0)
        classify_only.append(t1 - t0)
        cpu.append(c2 - c0)
        valid.append(len(c.labels))
    print(f"map {vmap.name}: {len(vmap.segments)} segments; {len(total)} scans of 1081 beams "
          f"(median {int(statistics.median(valid))} valid points); {len(regions.offered())} regions offered")
    print(f"wall clock: classify median {statistics.median(classify_only) * 1e3:.3f} ms; classify + regions "
          f"median {statistics.median(total) * 1e3:.3f} ms, p90 {np.percentile(total, 90) * 1e3:.3f} ms")
    # CPU time of this thread: what one core spends, whatever else the machine is running
    print(f"classify_and_update_regions (CPU time, median): {statistics.median(cpu) * 1e3:.3f} ms")


if __name__ == "__main__":
    main()
