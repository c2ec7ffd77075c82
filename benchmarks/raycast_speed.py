"""Ray-casting speed: beams per second for 1081-beam, 270-degree scans from 100 poses on real AMRL maps.

The issue's goal: >= 2 million beams/s on one core on AHG_Apartment (343 segments) and >= 1 million on
GDC1 (1289 segments). Maps are used as stored (no clean-up), so the segment counts are the issue's.
Poses are drawn (seed 0) in free space at least 0.3 m from any wall. Figures are medians over repeats.

    .venv/bin/python benchmarks/raycast_speed.py
"""

from __future__ import annotations

import sys
import time
from pathlib import Path

import numpy as np
from scipy.ndimage import distance_transform_edt

from live_bt.maps.convert import rasterize
from live_bt.maps.raycast import RayCaster, cast_rays_reference
from live_bt.maps.vectormap import read_segments

DATA = Path(__file__).resolve().parents[1] / ".." / "shared" / "data" / "amrl_maps"
BEAMS, FOV, POSES, REPEATS = 1081, np.radians(270.0), 100, 7
RANGE_MIN, RANGE_MAX = 0.02, 20.0


def free_poses(segments: np.ndarray, n: int, rng: np.random.Generator) -> np.ndarray:
    grid = rasterize(segments, 0.1)
    clearance = distance_transform_edt(grid.data == 0) * grid.resolution
    rows, cols = np.nonzero(clearance >= 0.3)
    pick = rng.choice(len(rows), n, replace=False)
    xy = grid.cell_to_world(rows[pick], cols[pick])
    return np.column_stack([xy, rng.uniform(-np.pi, np.pi, n)])


def median_time(fn, repeats: int) -> float:
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return float(np.median(times))


def main() -> int:
    if not DATA.is_dir():
        print(f"real maps not found at {DATA}", file=sys.stderr)
        return 1
    local = np.linspace(-FOV / 2, FOV / 2, BEAMS)
    t0 = time.perf_counter()
    RayCaster(np.array([[1.0, -1.0, 1.0, 1.0]])).cast_scans(np.zeros((1, 3)), local[:3])
    RayCaster(np.array([[1.0, -1.0, 1.0, 1.0]])).cast(0.0, 0.0, local[:3])
    print(f"first call (numba compile, or load from its cache): {time.perf_counter() - t0:.2f} s")
    results = {}
    for name in ("AHG_Apartment", "GDC1"):
        segs = read_segments(DATA / f"{name}.vectormap.txt")
        poses = free_poses(segs, POSES, np.random.default_rng(0))
        caster = RayCaster(segs)
        beams = POSES * BEAMS
        t_batch = median_time(lambda c=caster, p=poses: c.cast_scans(p, local, RANGE_MIN, RANGE_MAX), REPEATS)

        def per_pose(c=caster, p=poses):
            for x, y, yaw in p:
                c.cast(x, y, yaw + local, RANGE_MIN, RANGE_MAX)

        t_single = median_time(per_pose, REPEATS)
        few = poses[:5]
        t_ref = median_time(lambda s=segs, p=few: [cast_rays_reference(s, x, y, yaw + local, RANGE_MIN, RANGE_MAX)
                                                   for x, y, yaw in p], 3) * POSES / len(few)
        results[name] = beams / t_batch
        print(f"{name} ({len(segs)} segments, {POSES} poses x {BEAMS} beams): "
              f"cast_scans {beams / t_batch / 1e6:.2f} M beams/s, "
              f"cast per pose {beams / t_single / 1e6:.2f} M beams/s, "
              f"numpy all-pairs reference {beams / t_ref / 1e6:.3f} M beams/s")
    print(f"raycast_ahg_apartment: {results['AHG_Apartment'] / 1e6:.2f} Mbeams/s")
    print(f"raycast_gdc1: {results['GDC1'] / 1e6:.2f} Mbeams/s")
    return 0


if __name__ == "__main__":
    sys.exit(main())
