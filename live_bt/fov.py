"""Sensor fields of view as polygons in the map frame: the lidar rectangle and the camera triangle.

The paper's local costmaps are rectangular for the lidar and triangular for the camera; these are
the shapes the search map clips by line of sight and marks as observed.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .geometry import Pose2D


@dataclass(frozen=True)
class FoV:
    """A convex sensor footprint: ``kind`` is 'lidar' or 'camera', ``polygon`` (N, 2) in the map frame.

    ``origin`` is the sensor position (line of sight is traced from it) and ``max_range`` bounds it.
    """

    kind: str
    origin: tuple[float, float]
    polygon: np.ndarray
    max_range: float

    def contains(self, pts: np.ndarray) -> np.ndarray:
        """Boolean mask of (N, 2) points inside the polygon (convex, counter-clockwise)."""
        pts = np.asarray(pts, dtype=float).reshape(-1, 2)
        poly = self.polygon
        inside = np.ones(len(pts), dtype=bool)
        for i in range(len(poly)):
            a, b = poly[i], poly[(i + 1) % len(poly)]
            cross = (b[0] - a[0]) * (pts[:, 1] - a[1]) - (b[1] - a[1]) * (pts[:, 0] - a[0])
            inside &= cross >= -1e-12
        return inside

    def bounds(self) -> tuple[float, float, float, float]:
        """(xmin, ymin, xmax, ymax) of the polygon."""
        return (float(self.polygon[:, 0].min()), float(self.polygon[:, 1].min()),
                float(self.polygon[:, 0].max()), float(self.polygon[:, 1].max()))


def lidar_rectangle(pose: Pose2D, half_width: float, forward: float, backward: float | None = None) -> FoV:
    """Rectangle centred on the robot's lateral axis: ``forward`` ahead, ``backward`` behind, +-half_width.

    The paper's lidar local costmap; ``backward`` defaults to ``forward`` (a centred square window).
    """
    back = forward if backward is None else backward
    local = np.array([[-back, -half_width], [forward, -half_width], [forward, half_width], [-back, half_width]])
    return FoV("lidar", (pose.x, pose.y), pose.transform_points(local), math.hypot(max(forward, back), half_width))


def camera_triangle(pose: Pose2D, hfov: float, max_range: float) -> FoV:
    """Triangle from the camera centre with apex angle ``hfov`` and depth ``max_range`` along the heading."""
    half = hfov / 2.0
    side = max_range / math.cos(half)
    local = np.array([[0.0, 0.0],
                      [side * math.cos(-half), side * math.sin(-half)],
                      [side * math.cos(half), side * math.sin(half)]])
    return FoV("camera", (pose.x, pose.y), pose.transform_points(local), side)
