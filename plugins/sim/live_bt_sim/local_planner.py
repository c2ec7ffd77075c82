"""The local planner between a follower and its base: a rolling obstacle layer from the robot's own lidar.

Like a Nav2 / move_base local costmap, every return of the latest scan is an obstacle, whether the map
explains it or not; the footprint is inflated by ``margin``. Points are kept in the body frame of the
scan and carried to the current body frame through the change of the pose estimate (its short-term
change is good odometry), so the layer does not drift with the estimate; what lies in the lidar's blind
cone (the 90 deg behind a 270 deg lidar) is remembered from earlier scans until a scan sees that way again.

The follower asks for a body-frame velocity along u. The planner tries directions d_k = R(delta_k) u
(delta_k up to ``max_steer``) and sweeps the footprint along each: the disc of radius rho moving along d
first touches point q after s = q.d - sqrt(rho^2 - |q x d|^2). Braking uses the hard radius
(footprint + ``min_gap``), the preference the inflated one (footprint + ``margin``):

    speed(d)  = clip((s_hard(d) - buffer) / stop_distance, 0, 1) * limit(d)
    score(d)  = speed(d) * cos(delta) * (1/2 + 1/2 clip(s_soft(d) / look, 0, 1))

so the robot slows for what is ahead, steers off what it would brush, and stops short of anything it
would touch, also beyond its goal (a goal placed too near a wall by a drifted estimate).
"""

from __future__ import annotations

import math

import numpy as np

from live_bt.geometry import Pose2D
from live_bt.scan import LaserScan

from .config import SafetyParams
from .kernels import best_direction, moved_points, scan_points, with_blind_points

_BUFFER = 0.02  # m kept between the hard radius and the nearest point when fully braked


class LocalPlanner:
    """Steering and braking from the robot's own latest scan, and the obstacle points for replanning."""

    def __init__(self, params: SafetyParams, radius: float, max_vx: float, max_vy: float):
        self.params = params
        self.radius = float(radius)
        self.max_vx, self.max_vy = float(max_vx), float(max_vy)
        self._px = self._py = np.zeros(0)   # scan points within reach, body frame at scan time
        self._scan: LaserScan | None = None
        self._scan_pose: Pose2D | None = None
        self._reach = self.radius + params.margin + params.stop_distance + 1.0
        step = math.radians(params.steer_step)
        n = int(math.floor(math.radians(params.max_steer) / step + 1e-9))
        self._deltas = [0.0] + [s * k * step for k in range(1, n + 1) for s in (1.0, -1.0)]
        self._cos = np.array([math.cos(d) for d in self._deltas])
        self._sin = np.array([math.sin(d) for d in self._deltas])
        self.blocked_ahead = False          # the last command found the way ahead closed

    def set_scan(self, scan: LaserScan, est_pose: Pose2D) -> None:
        """Take a new scan: its points, plus the remembered points that lie in its blind cone.

        What the scan's field of view covers is cleared and re-marked from the scan itself (a costmap's
        raytrace clearing); what lies behind the lidar keeps the points seen there before, carried by odometry."""
        px, py = scan_points(scan.ranges, scan.angle_min, scan.angle_increment, scan.range_min, self._reach)
        if self._scan_pose is not None and len(self._px):
            qx, qy = self._current_points(est_pose)
            half = 0.5 * (scan.angle_max - scan.angle_min)
            mid = 0.5 * (scan.angle_max + scan.angle_min)
            px, py = with_blind_points(px, py, qx, qy, mid, half, self._reach)
        self._px, self._py = px, py
        self._scan, self._scan_pose = scan, est_pose

    def _current_points(self, est_pose: Pose2D) -> tuple[np.ndarray, np.ndarray]:
        """The scan's points in the current body frame: T_now^-1 T_scan p."""
        sp = self._scan_pose
        c, s = math.cos(est_pose.yaw), math.sin(est_pose.yaw)
        dx, dy = sp.x - est_pose.x, sp.y - est_pose.y
        tx, ty = c * dx + s * dy, -s * dx + c * dy
        dyaw = sp.yaw - est_pose.yaw
        cy, sy = math.cos(dyaw), math.sin(dyaw)
        return moved_points(self._px, self._py, cy, sy, tx, ty)

    def command(self, est_pose: Pose2D, vx: float, vy: float) -> tuple[float, float]:
        """The body-frame velocity to send for a wanted (vx, vy); (0, 0) when every direction is closed."""
        v = math.hypot(vx, vy)
        self.blocked_ahead = False
        if v < 1e-6 or self._scan_pose is None or not len(self._px):
            return vx, vy
        p = self.params
        qx, qy = self._current_points(est_pose)
        hard, soft = self.radius + p.min_gap, self.radius + p.margin
        look = p.stop_distance + self.radius
        ux, uy = vx / v, vy / v
        bx, by, self.blocked_ahead = best_direction(qx, qy, self._cos, self._sin, ux, uy, v, hard, soft,
                                                    p.stop_distance, look, _BUFFER, self.max_vx, self.max_vy)
        return bx, by

    def obstacle_points(self) -> np.ndarray:
        """Points of the latest scan within mark_radius, in the map frame as the estimate placed them then."""
        if self._scan is None:
            return np.zeros((0, 2))
        sc = self._scan
        mask = sc.valid_mask() & (sc.ranges <= self.params.mark_radius)
        return self._scan_pose.transform_points(sc.local_points(mask))
