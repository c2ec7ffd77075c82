"""Conversions between vector maps and occupancy grids: rasterize walls, and extract walls from a grid.

``rasterize`` marks every cell a segment passes through (exact grid traversal, so a wall is
4-connected and grid searches cannot slip diagonally through it); ``extract_segments`` turns the
occupied cells of a grid (e.g. a ROS map) back into line segments so analytic ray casting works on it.
"""

from __future__ import annotations

import math

import numpy as np

from ..geometry import Pose2D
from .occupancy import FREE, OCCUPIED, OccupancyGrid
from .vectormap import VectorMap

_EPS = 1e-9


def _as_segments(vmap) -> np.ndarray:
    seg = vmap.segments if isinstance(vmap, VectorMap) else vmap
    seg = np.asarray(seg, dtype=float)
    if seg.size == 0:
        return np.zeros((0, 4))
    if seg.ndim != 2 or seg.shape[1] != 4:
        raise ValueError(f"segments must be (N, 4) rows x1, y1, x2, y2, got shape {seg.shape}")
    return seg


def segment_cells(p0: np.ndarray, p1: np.ndarray) -> np.ndarray:
    """(K, 2) integer (col, row) of every unit cell the segment p0 -> p1 (in cell units) passes through.

    Breaks the segment at every grid-line crossing and takes the cell of each piece's midpoint. Where it
    crosses exactly through a cell corner, the cell one step along x is added so the chain stays 4-connected.
    """
    d = p1 - p0
    crossings = []
    for axis in (0, 1):
        if abs(d[axis]) > _EPS:
            lo, hi = sorted((p0[axis], p1[axis]))
            ks = np.arange(math.floor(lo) + 1, math.ceil(hi))
            crossings.append((ks - p0[axis]) / d[axis])
        else:
            crossings.append(np.zeros(0))
    tx, ty = crossings
    t = np.unique(np.clip(np.concatenate([[0.0, 1.0], tx, ty]), 0.0, 1.0))
    mids = (t[:-1] + t[1:]) / 2.0 if len(t) > 1 else t
    pts = [p0 + mids[:, None] * d, p0[None, :], p1[None, :]]
    if len(tx) and len(ty):
        j = np.clip(np.searchsorted(ty, tx) if d[1] > 0 else np.searchsorted(-ty, -tx), 0, len(ty) - 1)
        near = np.minimum(np.abs(ty[j] - tx), np.abs(ty[np.maximum(j - 1, 0)] - tx)) < 1e-7
        if near.any():
            corner = p0 + tx[near][:, None] * d
            pts.append(corner + np.array([math.copysign(1e-6, d[0]), -math.copysign(1e-6, d[1])]))
    cells = np.floor(np.concatenate(pts)).astype(np.int64)
    return np.unique(cells, axis=0)


def burn_segments(grid: OccupancyGrid, segments, value: int = OCCUPIED) -> OccupancyGrid:
    """Set every cell touched by ``segments`` (N, 4 world coords) to ``value`` in place; returns ``grid``.

    Parts of segments outside the grid are ignored.
    """
    seg = _as_segments(segments)
    if not len(seg):
        return grid
    res = grid.resolution
    a = grid._to_local(seg[:, 0:2]) / res
    b = grid._to_local(seg[:, 2:4]) / res
    for p0, p1 in zip(a, b):
        cells = segment_cells(p0, p1)
        ok = (cells[:, 0] >= 0) & (cells[:, 0] < grid.width) & (cells[:, 1] >= 0) & (cells[:, 1] < grid.height)
        grid.data[cells[ok, 1], cells[ok, 0]] = value
    return grid


def empty_grid(bounds: tuple[float, float, float, float], resolution: float, padding: float = 0.5,
               fill: int = FREE) -> OccupancyGrid:
    """An axis-aligned grid covering ``bounds`` (xmin, ymin, xmax, ymax) plus ``padding`` on every side."""
    xmin, ymin, xmax, ymax = (float(v) for v in bounds)
    if resolution <= 0:
        raise ValueError(f"resolution must be positive, got {resolution}")
    w = max(1, math.ceil((xmax - xmin + 2 * padding) / resolution - 1e-9))
    h = max(1, math.ceil((ymax - ymin + 2 * padding) / resolution - 1e-9))
    return OccupancyGrid(np.full((h, w), fill, dtype=np.int8), resolution, Pose2D(xmin - padding, ymin - padding, 0.0))


def rasterize(vmap, resolution: float, padding: float = 0.5, bounds=None) -> OccupancyGrid:
    """Occupancy grid of a vector map (or (N, 4) segments): wall cells 100, every other cell 0.

    The grid covers the map's bounds (or ``bounds`` = (xmin, ymin, xmax, ymax)) plus ``padding`` metres.
    """
    seg = _as_segments(vmap)
    if bounds is None:
        if not len(seg):
            raise ValueError("cannot rasterize an empty map without bounds")
        bounds = (min(seg[:, 0].min(), seg[:, 2].min()), min(seg[:, 1].min(), seg[:, 3].min()),
                  max(seg[:, 0].max(), seg[:, 2].max()), max(seg[:, 1].max(), seg[:, 3].max()))
    grid = empty_grid(bounds, resolution, padding)
    return burn_segments(grid, seg)
