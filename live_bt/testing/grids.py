"""Small synthetic occupancy grids (walls as occupied cells) for coverage and planning tests and benchmarks."""

from __future__ import annotations

import numpy as np

from live_bt.geometry import Pose2D
from live_bt.maps.occupancy import OccupancyGrid

RES = 0.1


def box_map(width: float, height: float, res: float = RES) -> np.ndarray:
    """A walled rectangle: (H, W) int8 with a one-cell wall all round."""
    h, w = int(round(height / res)), int(round(width / res))
    data = np.zeros((h, w), dtype=np.int8)
    data[0, :] = data[-1, :] = data[:, 0] = data[:, -1] = 100
    return data


def wall(data: np.ndarray, x0: float, y0: float, x1: float, y1: float, res: float = RES) -> None:
    """Fill the axis-aligned rectangle [x0, x1] x [y0, y1] (metres) with wall."""
    data[int(y0 / res):int(np.ceil(y1 / res)) + 1, int(x0 / res):int(np.ceil(x1 / res)) + 1] = 100


def grid(data: np.ndarray, res: float = RES) -> OccupancyGrid:
    """``data`` as an OccupancyGrid with its origin at (0, 0)."""
    return OccupancyGrid(data, res, Pose2D(0.0, 0.0, 0.0))


def two_rooms() -> OccupancyGrid:
    """12 m x 6 m: two rooms split by a wall at x = 6 with a 1 m door at y in [2.5, 3.5]."""
    d = box_map(12.0, 6.0)
    wall(d, 6.0, 0.0, 6.1, 2.5)
    wall(d, 6.0, 3.5, 6.1, 6.0)
    return grid(d)


def rooms_with_closet() -> OccupancyGrid:
    """two_rooms plus a sealed 1.5 m x 1.5 m closet in the corner of the left room (no door)."""
    d = two_rooms().data.copy()
    wall(d, 0.0, 4.4, 1.6, 4.5)
    wall(d, 1.5, 4.4, 1.6, 6.0)
    return grid(d)
