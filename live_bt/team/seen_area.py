"""Seen-cell queries over a search map: the layer a planner setting covers, and how much of an area it has seen.

SearchServer and RemoteServer both answer ``waypoint_observed`` with these, so the two ports agree.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from ..geometry import Pose2D
from ..maps.occupancy import OccupancyGrid
from .search_map import SearchMap


def planned_layer(search_map: SearchMap, setting: str) -> NDArray[np.bool_]:
    """Cells seen by the footprint the setting plans for: the camera for visual_cpp, the lidar otherwise."""
    return np.asarray(search_map.camera_seen if setting == "visual_cpp" else search_map.lidar_seen, dtype=bool)


def area_seen(layer: NDArray[np.bool_], grid: OccupancyGrid, pose: Pose2D, radius: float, fraction: float) -> bool:
    """Whether ``fraction`` of the free cells of ``grid`` within ``radius`` (a square window) of ``pose`` are in
    ``layer``; False when the window holds no free cell."""
    r = max(1, int(round(radius / grid.resolution)))
    rows, cols = grid.world_to_cell(np.array([[pose.x, pose.y]]))
    r0, c0 = int(np.asarray(rows).ravel()[0]), int(np.asarray(cols).ravel()[0])
    h, w = layer.shape
    win = layer[max(r0 - r, 0):min(r0 + r + 1, h), max(c0 - r, 0):min(c0 + r + 1, w)]
    free = np.asarray(grid.data, dtype=np.int16)[max(r0 - r, 0):min(r0 + r + 1, h),
                                                 max(c0 - r, 0):min(c0 + r + 1, w)] == 0
    return bool(free.any() and win[free].mean() >= fraction)
