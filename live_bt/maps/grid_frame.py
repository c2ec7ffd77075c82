"""Where the cells of a grid lie in the world: world point <-> cell index, for every grid of the project.

Convention: ``data[row, col]``, row <-> y, col <-> x, row 0 at the origin; cell (r, c) covers
[c res, (c + 1) res) x [r res, (r + 1) res) of the grid frame and has its centre at origin +
((c + 0.5) res, (r + 0.5) res). The grid frame is the world frame moved to ``origin_xy`` and turned
by ``yaw`` (map_server origins may carry one; the planners and the search map need yaw 0).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class GridFrame:
    """A grid of ``shape`` (H, W) square cells of ``resolution`` m whose cell (0, 0) corner is at ``origin_xy``."""

    origin_xy: tuple[float, float]
    resolution: float
    shape: tuple[int, int]
    yaw: float = 0.0

    def to_local(self, xy) -> np.ndarray:
        """World points (..., 2) in the grid frame (metres from the origin along the grid's x and y)."""
        d = np.asarray(xy, dtype=float) - np.array(self.origin_xy)
        if self.yaw == 0.0:
            return d
        c, s = math.cos(self.yaw), math.sin(self.yaw)
        return np.stack([c * d[..., 0] + s * d[..., 1], -s * d[..., 0] + c * d[..., 1]], axis=-1)

    def to_world(self, local) -> np.ndarray:
        """Grid-frame points (..., 2) in the world."""
        local = np.asarray(local, dtype=float)
        ox, oy = self.origin_xy
        if self.yaw == 0.0:
            return local + np.array(self.origin_xy)
        c, s = math.cos(self.yaw), math.sin(self.yaw)
        return np.stack([ox + c * local[..., 0] - s * local[..., 1], oy + s * local[..., 0] + c * local[..., 1]],
                        axis=-1)

    def to_cell_units(self, xy) -> np.ndarray:
        """World points (..., 2) as continuous (col, row) coordinates: cell (r, c) spans [c, c + 1) x [r, r + 1)."""
        return self.to_local(xy) / self.resolution

    def world_to_cell(self, xy) -> tuple[np.ndarray, np.ndarray]:
        """(rows, cols) int64 of the cells holding world points (..., 2), each of shape (...); not bounds-checked."""
        units = self.to_cell_units(xy)
        return np.floor(units[..., 1]).astype(np.int64), np.floor(units[..., 0]).astype(np.int64)

    def cell_to_world(self, rows, cols) -> np.ndarray:
        """World xy (..., 2) of the centres of cells (rows, cols)."""
        rows = np.asarray(rows, dtype=float)
        cols = np.asarray(cols, dtype=float)
        return self.to_world(np.stack([(cols + 0.5) * self.resolution, (rows + 0.5) * self.resolution], axis=-1))

    def in_bounds(self, rows, cols) -> np.ndarray:
        """Bool mask of the cells (rows, cols) that lie on the grid."""
        rows, cols = np.asarray(rows), np.asarray(cols)
        return (rows >= 0) & (rows < self.shape[0]) & (cols >= 0) & (cols < self.shape[1])

    def clipped_cells(self, xy) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(rows, cols, in_bounds) of world points (N, 2), rows and cols clipped onto the grid (safe to index with)."""
        rows, cols = self.world_to_cell(np.asarray(xy, dtype=float).reshape(-1, 2))
        ok = self.in_bounds(rows, cols)
        return np.clip(rows, 0, self.shape[0] - 1), np.clip(cols, 0, self.shape[1] - 1), ok


class OnGridFrame:
    """The point <-> cell methods of a grid that has a ``frame`` (GridFrame): (N, 2) points in, (N,) cells out."""

    frame: GridFrame

    def world_to_cell(self, xy) -> tuple[np.ndarray, np.ndarray]:
        """(rows, cols) of the cells holding the (N, 2) or (2,) points; may lie outside the grid."""
        return self.frame.world_to_cell(np.asarray(xy, dtype=float).reshape(-1, 2))

    def cell_to_world(self, rows, cols) -> np.ndarray:
        """(N, 2) centres of cells."""
        return self.frame.cell_to_world(rows, cols).reshape(-1, 2)

    def in_bounds(self, rows, cols) -> np.ndarray:
        """Bool mask of the cells that lie on the grid."""
        return self.frame.in_bounds(rows, cols)
