"""Local path follower of the omnidirectional (HSR) base: pure pursuit on the path, heading control apart.

Same interface as the A1's carrot planner (``set_path(path, goal)``, ``update(pose, now) -> Command``,
``stop()``), so the simulator drives either base the same way. It steers by whatever pose it is given:
in the simulator that is the drifting estimate, which is how drift turns into contacts.

The velocity points at a carrot ``lookahead`` metres ahead along the path, with the speed that can
still stop at the goal (v = min(v_max, sqrt(2 a d))); the body turns to face the direction of travel
(so the head camera looks ahead) and, near the goal, to the goal's yaw.
"""

from __future__ import annotations

import math

import numpy as np
from live_bt_a1.carrot_planner import REACHED, RUNNING, STUCK, Command

from live_bt.geometry import Pose2D, wrap_angle
from live_bt.path_following import PolylineCursor, braking_turn_rate, inside_goal, stopping_speed

from .config import FollowerParams
from .robot_body import BodyLimits


class HolonomicFollower:
    """Pure pursuit for an omnidirectional base."""

    def __init__(self, params: FollowerParams, limits: BodyLimits):
        self.params = params
        self.limits = limits
        self.stop()

    def stop(self) -> None:
        self._line = PolylineCursor()
        self._goal: Pose2D | None = None
        self._state = REACHED
        self._at_goal = False
        self._ref = (math.inf, 0.0)

    @property
    def state(self) -> str:
        return self._state

    def set_path(self, path: np.ndarray | None, goal: Pose2D) -> None:
        pts = [] if path is None else np.asarray(path, dtype=float).reshape(-1, 2).tolist()
        self._line = PolylineCursor(pts, end=(goal.x, goal.y))
        self._goal = goal
        self._state = RUNNING
        self._at_goal = False
        self._ref = (math.inf, -math.inf)

    def _turn(self, err: float) -> float:
        p = self.params
        return braking_turn_rate(err, p.yaw_gain, self.limits.max_wz, p.max_ang_accel)

    def _progress(self, metric: float, now: float) -> None:
        if metric <= self._ref[0] - 0.1 or self._ref[1] == -math.inf:
            self._ref = (metric, now)
        elif now - self._ref[1] > self.params.stuck_timeout:
            self._state = STUCK

    def update(self, pose: Pose2D, now: float) -> Command:
        p = self.params
        if self._goal is None or self._state != RUNNING:
            return Command(0.0, 0.0, 0.0, self._state)
        goal = self._goal
        dist_goal = math.hypot(goal.x - pose.x, goal.y - pose.y)
        self._at_goal = inside_goal(self._at_goal, dist_goal, p.goal_tolerance_xy)
        if self._at_goal:
            err = wrap_angle(goal.yaw - pose.yaw)
            if abs(err) <= p.goal_tolerance_yaw:
                self._state = REACHED
                return Command(0.0, 0.0, 0.0, REACHED)
            self._progress(abs(err), now)
            return Command(0.0, 0.0, self._turn(err), self._state)
        s, cross = self._line.project(pose.x, pose.y, p.lookahead)
        cx, cy = self._line.point_at(s + p.lookahead)
        dx, dy = cx - pose.x, cy - pose.y
        norm = math.hypot(dx, dy)
        if norm < 1e-9:
            dx, dy, norm = goal.x - pose.x, goal.y - pose.y, max(dist_goal, 1e-9)
        travel = math.atan2(dy, dx)
        heading = travel if (p.face_travel and dist_goal > p.align_distance) else goal.yaw
        err = wrap_angle(heading - pose.yaw)
        v = stopping_speed(dist_goal - 0.5 * p.goal_tolerance_xy, self.limits.max_vx, p.max_accel)
        if p.face_travel and dist_goal > p.align_distance:
            v *= max(0.25, math.cos(min(abs(err), math.pi / 2)))  # mostly look where it goes
        self._progress(self._line.length - s + cross, now)
        if self._state == STUCK:
            return Command(0.0, 0.0, 0.0, STUCK)
        # world-frame velocity toward the carrot, expressed in the body frame
        c, sn = math.cos(pose.yaw), math.sin(pose.yaw)
        ux, uy = dx / norm, dy / norm
        return Command(v * (c * ux + sn * uy), v * (-sn * ux + c * uy), self._turn(err), RUNNING)
