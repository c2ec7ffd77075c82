"""Candidate viewpoints on reachable free space and the cells each one covers.

Lidar sets are the disc inscribed in the lidar costmap rectangle (so a waypoint covers it whatever the
direction of travel), camera sets the camera triangle at a few headings; both clipped by line of sight.
"""

from __future__ import annotations

import numpy as np
from scipy import ndimage

from ..fov import FoV, camera_triangle, lidar_rectangle
from ..geometry import Pose2D
from .grid import PlanningGrid
from .los import polygon_cells, visible_cells_at_centres, visible_sector_cells


def sample_positions(region: np.ndarray, spacing_cells: float, rng: np.random.Generator,
                     max_gap_cells: float | None = None) -> np.ndarray:
    """Cell positions (N, 2) on a jittered lattice inside ``region``, filled in where it leaves gaps.

    Narrow places the lattice misses (corridors, small rooms) get the points of a lattice half, then a
    quarter as fine that lie farther than ``max_gap_cells`` (default 0.75 spacing) from every candidate,
    and last, one by one, the cells still farthest from any.
    """
    h, w = region.shape
    s = max(1.0, float(spacing_cells))
    gap = 0.75 * s if max_gap_cells is None else max_gap_cells
    off = rng.uniform(0.0, s, size=2)
    seeds = np.zeros_like(region, dtype=bool)
    for step in (s, s / 2, s / 4):
        step = max(1.0, step)
        rr = np.arange(off[0] % step, h, step).astype(np.int64)
        cc = np.arange(off[1] % step, w, step).astype(np.int64)
        gr, gc = np.meshgrid(rr, cc, indexing="ij")
        ok = region[gr, gc]
        if seeds.any():
            dist = ndimage.distance_transform_edt(~seeds)
            ok &= dist[gr, gc] > gap
        seeds[gr[ok], gc[ok]] = True
    if region.any():
        dist = ndimage.distance_transform_edt(~seeds) if seeds.any() else np.full(region.shape, np.inf)
        dist = np.where(region, dist, -1.0)
        rr, cc = np.nonzero(region)
        for _ in range(20):
            k = int(np.argmax(dist))
            if dist.flat[k] <= gap:
                break
            seeds.flat[k] = True
            kr, kc = divmod(k, w)  # the new seed's distances: what the transform gives, sqrt(dr^2 + dc^2)
            near = np.sqrt((rr - kr).astype(np.float64) ** 2 + (cc - kc).astype(np.float64) ** 2)
            dist[rr, cc] = np.minimum(dist[rr, cc], near)
    return np.argwhere(seeds).astype(np.int64).reshape(-1, 2)


def lidar_sets(pg: PlanningGrid, cells: np.ndarray, radius: float) -> list[np.ndarray]:
    """Flat cell indices in line of sight within ``radius`` (m) of each candidate cell."""
    return visible_cells_at_centres(pg.blocked, cells, radius / pg.resolution)


def camera_sets(pg: PlanningGrid, cells: np.ndarray, headings: np.ndarray, hfov: float,
                max_range: float) -> tuple[tuple[np.ndarray, np.ndarray], np.ndarray, np.ndarray]:
    """Camera-triangle cell sets for every (candidate cell, heading) pair.

    Returns the sets (CSR pair indptr, indices: los.visible_sector_cells) and, per set, the candidate index
    and the heading.
    """
    sets = visible_sector_cells(pg.blocked, cells, headings, hfov, max_range / pg.resolution)
    owner = np.repeat(np.arange(len(cells), dtype=np.int64), len(headings))
    yaw = np.tile(np.asarray(headings, dtype=float), len(cells))
    return sets, owner, yaw


def fov_of(kind: str, pose: Pose2D, robot) -> FoV:
    """The robot's sensor footprint at ``pose``: 'lidar' rectangle or 'camera' triangle (live_bt.fov)."""
    if kind == "lidar":
        return lidar_rectangle(pose, robot.lidar.costmap_half_width, robot.lidar.costmap_forward)
    return camera_triangle(pose, robot.camera.hfov, robot.camera.max_range)


def footprint_cells(pg: PlanningGrid, fov: FoV) -> np.ndarray:
    """Flat indices of the cells whose centres lie in ``fov`` and in line of sight of its origin."""
    return footprints(pg, [fov])[0]


def footprints(pg: PlanningGrid, fovs: list[FoV]) -> list[np.ndarray]:
    """footprint_cells for many FoVs at once (one kernel call per polygon size)."""
    out: list[np.ndarray] = [np.zeros(0, dtype=np.int32)] * len(fovs)
    frame = pg.frame
    by_k: dict[int, list[int]] = {}
    for i, f in enumerate(fovs):
        rows, cols = frame.world_to_cell(np.array([f.origin], dtype=float))
        if frame.in_bounds(rows, cols)[0]:
            by_k.setdefault(len(f.polygon), []).append(i)
    for idx in by_k.values():
        sensors = frame.to_cell_units(np.array([fovs[i].origin for i in idx], dtype=float))[:, ::-1]  # (row, col)
        polys = frame.to_cell_units(_ccw(np.stack([fovs[i].polygon for i in idx])))
        for i, cells in zip(idx, polygon_cells(pg.blocked, sensors, polys)):
            out[i] = cells
    return out


def _ccw(polys: np.ndarray) -> np.ndarray:
    """Polygons (N, K, 2) with their vertices in counter-clockwise order (clockwise ones reversed)."""
    x, y = polys[..., 0], polys[..., 1]
    area = 0.5 * np.sum(x * np.roll(y, -1, axis=-1) - np.roll(x, -1, axis=-1) * y, axis=-1)
    return np.where((area >= 0)[:, None, None], polys, polys[:, ::-1])
