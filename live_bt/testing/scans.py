"""Laser scans simulated by ray casting wall segments plus unmapped boxes and people, for perception tests."""

from __future__ import annotations

import math

import numpy as np

from live_bt.geometry import Pose2D
from live_bt.maps.raycast import cast_rays
from live_bt.scan import LaserScan, beam_angles

# a 10 m x 8 m room with an interior wall from the top down to y = 5.5
ROOM = np.array([[0, 0, 10, 0], [10, 0, 10, 8], [10, 8, 0, 8], [0, 8, 0, 0], [4, 8, 4, 5.5]], float)


def polygon_segments(poly) -> np.ndarray:
    """The closed polygon's edges as (N, 4) segments."""
    poly = np.asarray(poly, float)
    return np.column_stack([poly, np.roll(poly, -1, axis=0)])


def box(cx, cy, length=0.5, width=0.35, yaw=0.0) -> np.ndarray:
    """Segments of a rectangle (a suitcase-sized box by default)."""
    c, s = math.cos(yaw), math.sin(yaw)
    local = np.array([[-length / 2, -width / 2], [length / 2, -width / 2], [length / 2, width / 2],
                      [-length / 2, width / 2]])
    return polygon_segments(local @ np.array([[c, s], [-s, c]]) + [cx, cy])


def person(cx, cy, radius=0.2, sides=10) -> np.ndarray:
    """Segments of a person-sized regular polygon."""
    t = np.arange(sides) * 2 * math.pi / sides
    return polygon_segments(np.column_stack([cx + radius * np.cos(t), cy + radius * np.sin(t)]))


def simulate_scan(segments, pose: Pose2D, rng: np.random.Generator, beams=1081, fov=1.5 * math.pi,
                  range_max=20.0, range_min=0.05, noise=0.01, stamp=0.0) -> tuple[LaserScan, np.ndarray]:
    """A LaserScan from ``pose`` against ``segments`` and, per beam, the true segment hit (-1 none)."""
    a0, inc = beam_angles(fov, beams)
    angles = a0 + inc * np.arange(beams)
    r, idx = cast_rays(segments, pose.x, pose.y, pose.yaw + angles, range_min, range_max)
    r = np.where(idx >= 0, r + rng.normal(0.0, noise, beams), range_max)
    return LaserScan(a0, inc, range_min, range_max, r.astype(np.float32), stamp=stamp), idx
