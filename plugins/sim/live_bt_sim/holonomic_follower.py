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

from .config import FollowerParams
from .robot_body import BodyLimits


class HolonomicFollower:
    """Pure pursuit for an omnidirectional base."""

    def __init__(self, params: FollowerParams, limits: BodyLimits):
        self.params = params
        self.limits = limits
        self.stop()

    def stop(self) -> None:
        self._xs: list[float] = []
        self._ys: list[float] = []
        self._cum: list[float] = []
        self._seg = 0
        self._goal: Pose2D | None = None
        self._state = REACHED
        self._at_goal = False
        self._ref = (math.inf, 0.0)

    @property
    def state(self) -> str:
        return self._state

    def set_path(self, path: np.ndarray | None, goal: Pose2D) -> None:
        pts = [] if path is None else np.asarray(path, dtype=float).reshape(-1, 2).tolist()
        xs, ys = [], []
        for x, y in pts + [[goal.x, goal.y]]:
            if not xs or math.hypot(x - xs[-1], y - ys[-1]) > 1e-9:
                xs.append(x)
                ys.append(y)
        cum = [0.0]
        for i in range(1, len(xs)):
            cum.append(cum[-1] + math.hypot(xs[i] - xs[i - 1], ys[i] - ys[i - 1]))
        self._xs, self._ys, self._cum = xs, ys, cum
        self._seg = 0
        self._goal = goal
        self._state = RUNNING
        self._at_goal = False
        self._ref = (math.inf, -math.inf)

    def _project(self, px: float, py: float) -> tuple[float, float]:
        """Arc length and distance of the nearest path point, searching forward from the current segment."""
        xs, ys, cum = self._xs, self._ys, self._cum
        if len(xs) == 1:
            return 0.0, math.hypot(px - xs[0], py - ys[0])
        best = (math.inf, 0.0, self._seg)
        horizon = cum[self._seg] + 2.0 * self.params.lookahead + 1.0
        for i in range(self._seg, len(xs) - 1):
            ax, ay = xs[i], ys[i]
            dx, dy = xs[i + 1] - ax, ys[i + 1] - ay
            l2 = dx * dx + dy * dy
            t = min(1.0, max(0.0, ((px - ax) * dx + (py - ay) * dy) / l2)) if l2 > 0 else 0.0
            d = math.hypot(px - ax - t * dx, py - ay - t * dy)
            if d < best[0] - 1e-12:
                best = (d, cum[i] + t * (cum[i + 1] - cum[i]), i)
            if cum[i] > horizon:
                break
        self._seg = best[2]
        return best[1], best[0]

    def _point_at(self, s: float) -> tuple[float, float]:
        xs, ys, cum = self._xs, self._ys, self._cum
        if s >= cum[-1]:
            return xs[-1], ys[-1]
        i = self._seg
        while i < len(xs) - 2 and cum[i + 1] < s:
            i += 1
        seg = cum[i + 1] - cum[i]
        t = 0.0 if seg <= 0 else (s - cum[i]) / seg
        return xs[i] + t * (xs[i + 1] - xs[i]), ys[i] + t * (ys[i + 1] - ys[i])

    def _turn(self, err: float) -> float:
        p, lim = self.params, self.limits
        w = min(abs(p.yaw_gain * err), lim.max_wz, math.sqrt(2.0 * p.max_ang_accel * abs(err)))
        return math.copysign(w, err)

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
        if self._at_goal and dist_goal > 2.0 * p.goal_tolerance_xy:
            self._at_goal = False
        if not self._at_goal and dist_goal <= p.goal_tolerance_xy:
            self._at_goal = True
        if self._at_goal:
            err = wrap_angle(goal.yaw - pose.yaw)
            if abs(err) <= p.goal_tolerance_yaw:
                self._state = REACHED
                return Command(0.0, 0.0, 0.0, REACHED)
            self._progress(abs(err), now)
            return Command(0.0, 0.0, self._turn(err), self._state)
        s, cross = self._project(pose.x, pose.y)
        cx, cy = self._point_at(s + p.lookahead)
        dx, dy = cx - pose.x, cy - pose.y
        norm = math.hypot(dx, dy)
        if norm < 1e-9:
            dx, dy, norm = goal.x - pose.x, goal.y - pose.y, max(dist_goal, 1e-9)
        travel = math.atan2(dy, dx)
        heading = travel if (p.face_travel and dist_goal > p.align_distance) else goal.yaw
        err = wrap_angle(heading - pose.yaw)
        v = min(self.limits.max_vx, math.sqrt(2.0 * p.max_accel * max(dist_goal - 0.5 * p.goal_tolerance_xy, 0.0)))
        if p.face_travel and dist_goal > p.align_distance:
            v *= max(0.25, math.cos(min(abs(err), math.pi / 2)))  # mostly look where it goes
        self._progress(self._cum[-1] - s + cross, now)
        if self._state == STUCK:
            return Command(0.0, 0.0, 0.0, STUCK)
        # world-frame velocity toward the carrot, expressed in the body frame
        c, sn = math.cos(pose.yaw), math.sin(pose.yaw)
        ux, uy = dx / norm, dy / norm
        return Command(v * (c * ux + sn * uy), v * (-sn * ux + c * uy), self._turn(err), RUNNING)
