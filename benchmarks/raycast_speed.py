"""Ray-casting speed: beams per CPU second of 1081-beam, 270-degree scans, on the path missions call.

Missions (the simulated lidar and camera, the classifier and its re-casts) call ``RayCaster.cast`` once per
pose: that is the headline. ``cast_scans`` (visibility.py, target placement) runs the same kernel over many
poses in one call. Scenes: AHG_Apartment (343 segments) and GDC1 (1289) as stored in ../shared/data, from
100 poses drawn (seed 0) in free space at least 0.3 m from any wall; and a synthetic 100 m x 100 m floor of
50,000 short segments (0.2-1 m, seed 0) from 100 poses, where the spatial index is what keeps a cast cheap.
Medians over repeats of process CPU time. Goal (issue 16): >= 5 M beams/s per pose at 50,000 segments.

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
CLUTTER, SIDE = 50_000, 100.0


def free_poses(segments: np.ndarray, n: int, rng: np.random.Generator) -> np.ndarray:
    grid = rasterize(segments, 0.1)
    clearance = distance_transform_edt(grid.data == 0) * grid.resolution
    rows, cols = np.nonzero(clearance >= 0.3)
    pick = rng.choice(len(rows), n, replace=False)
    xy = grid.cell_to_world(rows[pick], cols[pick])
    return np.column_stack([xy, rng.uniform(-np.pi, np.pi, n)])


def clutter_scene(rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
    """CLUTTER segments of 0.2-1 m at random places and headings on a SIDE x SIDE floor, and POSES poses."""
    centre = rng.uniform(0.0, SIDE, (CLUTTER, 2))
    heading = rng.uniform(0.0, np.pi, CLUTTER)
    half = 0.5 * rng.uniform(0.2, 1.0, CLUTTER)[:, None] * np.column_stack([np.cos(heading), np.sin(heading)])
    poses = np.column_stack([rng.uniform(5.0, SIDE - 5.0, (POSES, 2)), rng.uniform(-np.pi, np.pi, POSES)])
    return np.hstack([centre - half, centre + half]), poses


def median_cpu(fn, repeats: int) -> float:
    times = []
    for _ in range(repeats):
        t0 = time.process_time()
        fn()
        times.append(time.process_time() - t0)
    return float(np.median(times))


def main() -> int:
    if not DATA.is_dir():
        print(f"real maps not found at {DATA}", file=sys.stderr)
        return 1
    local = np.linspace(-FOV / 2, FOV / 2, BEAMS)
    t0 = time.process_time()
    RayCaster(np.array([[1.0, -1.0, 1.0, 1.0]])).cast_scans(np.zeros((1, 3)), local[:3])
    RayCaster(np.array([[1.0, -1.0, 1.0, 1.0]])).cast(0.0, 0.0, local[:3])
    print(f"first call (numba compile, or load from its cache): {time.process_time() - t0:.2f} s CPU")
    scenes = {name: (segs, free_poses(segs, POSES, np.random.default_rng(0)))
              for name in ("AHG_Apartment", "GDC1") for segs in [read_segments(DATA / f"{name}.vectormap.txt")]}
    scenes["clutter_50k"] = clutter_scene(np.random.default_rng(0))
    per_pose_rate = {}
    for name, (segs, poses) in scenes.items():
        t0 = time.process_time()
        caster = RayCaster(segs)
        t_index = time.process_time() - t0
        beams = POSES * BEAMS
        t_batch = median_cpu(lambda c=caster, p=poses: c.cast_scans(p, local, RANGE_MIN, RANGE_MAX), REPEATS)

        def per_pose(c=caster, p=poses):
            for x, y, yaw in p:
                c.cast(x, y, yaw + local, RANGE_MIN, RANGE_MAX)

        t_single = median_cpu(per_pose, REPEATS)
        few = poses[:2]
        t_ref = median_cpu(lambda s=segs, p=few: [cast_rays_reference(s, x, y, yaw + local, RANGE_MIN, RANGE_MAX)
                                                  for x, y, yaw in p], 1) * POSES / len(few)
        per_pose_rate[name] = beams / t_single
        print(f"{name} ({len(segs)} segments, index {t_index * 1e3:.0f} ms; {POSES} poses x {BEAMS} beams): "
              f"cast per pose {beams / t_single / 1e6:.2f} M beams/s ({t_single / POSES * 1e6:.0f} us a scan), "
              f"cast_scans {beams / t_batch / 1e6:.2f} M beams/s, "
              f"numpy all-pairs reference {beams / t_ref / 1e6:.3f} M beams/s", flush=True)
    print(f"raycast_ahg_apartment: {per_pose_rate['AHG_Apartment'] / 1e6:.2f} Mbeams/s")
    print(f"raycast_gdc1: {per_pose_rate['GDC1'] / 1e6:.2f} Mbeams/s")
    print(f"raycast_clutter_50k: {per_pose_rate['clutter_50k'] / 1e6:.2f} Mbeams/s")
    return 0


if __name__ == "__main__":
    sys.exit(main())
