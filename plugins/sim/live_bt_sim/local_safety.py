"""The local safety layer between a follower and its base: brake for what the lidar sees ahead.

Scan points are kept in the body frame of the scan and carried to the current body frame through the
change of the pose estimate (the estimate drifts slowly, so its short-term change is good odometry).
For a commanded velocity direction u, a point at along-track a = p.u and cross-track l = |p x u|
blocks when l is under its corridor half-width; the speed is scaled by
clip((a_min - r - 0.05) / stop_distance, 0, 1).

Like a costmap with a static layer, points the map explains (placed by the estimate within
``map_match`` of a mapped wall: the EnML LTF test) are left to the global plan, which already keeps off
the walls, and only a narrow central corridor is guarded against them; unexplained points (clutter,
people, targets) are guarded across the whole footprint plus a margin. So drift, which moves the
true robot off its planned clearance while its walls still look mapped, ends in side swipes (bumps),
while unmapped obstacles are braked for and planned around.
"""

from __future__ import annotations

import math

import numpy as np

from live_bt.geometry import Pose2D
from live_bt.scan import LaserScan

from .config import SafetyParams
from .kernels import corridor_gap, near_points

_BUFFER = 0.05  # m kept between the footprint and the nearest point when fully braked
_NO_MAP = np.zeros((0, 0))


class LocalSafety:
    """Braking and obstacle marking from the robot's own latest scan."""

    def __init__(self, params: SafetyParams, radius: float, navgrid=None):
        self.params = params
        self.radius = float(radius)
        self.navgrid = navgrid              # its ``clearance`` grid tells mapped from unmapped points
        self._px = self._py = np.zeros(0)   # scan points within the braking reach, body frame at scan time
        self._hw = np.zeros(0)              # their corridor half-widths
        self._scan: LaserScan | None = None
        self._scan_pose: Pose2D | None = None
        self._reach = self.radius + params.stop_distance + 0.5

    def set_scan(self, scan: LaserScan, est_pose: Pose2D) -> None:
        p, ng = self.params, self.navgrid
        if ng is not None:
            clear, ox, oy, res = ng.clearance, ng.origin_xy[0], ng.origin_xy[1], ng.resolution
        else:  # no map: everything counts as unmapped
            clear, ox, oy, res = _NO_MAP, 0.0, 0.0, 1.0
        px, py, hw = near_points(scan.ranges, scan.angle_min, scan.angle_increment, scan.range_min, self._reach,
                                 est_pose.x, est_pose.y, est_pose.yaw, clear, ox, oy, res, p.map_match,
                                 p.core_half_width, self.radius + p.side_margin)
        self._px, self._py, self._hw = px, py, hw
        self._scan, self._scan_pose = scan, est_pose

    def brake(self, est_pose: Pose2D, vx: float, vy: float, remaining: float = math.inf) -> float:
        """Speed factor in [0, 1] for a body-frame velocity command (vx, vy).

        Obstacles farther than ``remaining`` (m to the goal) plus the footprint do not count: the robot
        stops at the goal before it gets there."""
        v = math.hypot(vx, vy)
        if v < 1e-6 or self._scan_pose is None or not len(self._px):
            return 1.0
        # scan body frame -> current body frame: T_now^-1 T_scan = (R_now^T (p_scan - p_now), yaw_scan - yaw_now)
        sp = self._scan_pose
        c, s = math.cos(est_pose.yaw), math.sin(est_pose.yaw)
        dx, dy = sp.x - est_pose.x, sp.y - est_pose.y
        dyaw = sp.yaw - est_pose.yaw
        along = corridor_gap(self._px, self._py, self._hw, c * dx + s * dy, -s * dx + c * dy, math.cos(dyaw),
                             math.sin(dyaw), vx / v, vy / v)
        if along == math.inf or along >= remaining + self.radius:
            return 1.0
        gap = along - self.radius - _BUFFER
        return min(1.0, max(0.0, gap / self.params.stop_distance))

    def obstacle_points(self, est_pose: Pose2D) -> np.ndarray:
        """Points of the latest scan within mark_radius, in the map frame as the estimate placed them then."""
        if self._scan is None:
            return np.zeros((0, 2))
        sc = self._scan
        mask = sc.valid_mask() & (sc.ranges <= self.params.mark_radius)
        return self._scan_pose.transform_points(sc.local_points(mask))
