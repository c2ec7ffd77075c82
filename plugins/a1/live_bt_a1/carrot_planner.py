"""The A1's carrot planner (the paper: "The A1 leverages a carrot planner to navigate to waypoints").

Chases a carrot point a lookahead distance ahead along the path, turns in place when the carrot is far
off heading, aligns to the goal heading at the end, and reports lack of progress as ``stuck``.
Every command is clamped to the configured speed and acceleration limits, and configuration values
above the A1's hardware ceilings are refused. Pure Python (no numpy in the loop): it runs at 20+ Hz
per robot in simulation, much faster than real time.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, fields
from typing import Any

import numpy as np

from live_bt.dataclass_mapping import dataclass_from_mapping
from live_bt.geometry import Pose2D, wrap_angle
from live_bt.path_following import PolylineCursor, braking_turn_rate, inside_goal, stopping_speed

# Limits no configuration may exceed (Unitree A1 walking gait, with a margin below what the base accepts).
HARDWARE_CEILINGS: dict[str, float] = {
    "max_vx": 1.2,   # m/s forward/backward
    "max_vy": 0.6,   # m/s sideways
    "max_wz": 2.5,   # rad/s yaw rate
    "max_ax": 2.0,   # m/s^2
    "max_ay": 1.0,   # m/s^2
    "max_aw": 4.0,   # rad/s^2
}

RUNNING, REACHED, STUCK = "running", "reached", "stuck"


@dataclass(frozen=True)
class Command:
    """A body-frame velocity command (vx forward, vy left, wz counter-clockwise) and the planner's state."""

    vx: float
    vy: float
    wz: float
    state: str = RUNNING

    @property
    def is_zero(self) -> bool:
        return self.vx == 0.0 and self.vy == 0.0 and self.wz == 0.0


@dataclass(frozen=True)
class CarrotParams:
    """Tuning and limits of the carrot planner; validated on construction (ValueError naming the key)."""

    lookahead: float = 0.5           # m, carrot distance ahead along the path
    max_vx: float = 0.6              # m/s
    max_vy: float = 0.3              # m/s (the A1 can side-step; 0 gives a unicycle)
    max_wz: float = 1.0              # rad/s
    max_ax: float = 1.0              # m/s^2
    max_ay: float = 0.5              # m/s^2
    max_aw: float = 2.0              # rad/s^2
    heading_gain: float = 2.0        # wz = gain * bearing error (rad/s per rad), then clamped
    turn_in_place_angle: float = 0.8  # rad: carrot bearing beyond which the robot stops and turns
    goal_tolerance_xy: float = 0.15  # m
    goal_tolerance_yaw: float = 0.15  # rad
    align_final_heading: bool = True  # turn to the goal's yaw once within the position tolerance
    stuck_timeout: float = 5.0       # s without progress before reporting stuck
    stuck_min_progress: float = 0.1  # m of remaining-distance reduction that counts as progress
    stuck_min_rotation: float = 0.2  # rad of heading-error reduction that counts as progress when turning
    control_period: float = 0.05     # s, assumed dt on the first update and the cap on a long gap is 10x this

    def __post_init__(self):
        for f in fields(self):
            v = getattr(self, f.name)
            if f.name == "align_final_heading":
                if not isinstance(v, bool):
                    raise ValueError(f"carrot planner parameter '{f.name}' must be true or false, got {v!r}")
                continue
            if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
                raise ValueError(f"carrot planner parameter '{f.name}' must be a finite number, got {v!r}")
            allow_zero = f.name in ("max_vy", "max_ay")
            if v < 0 or (v == 0 and not allow_zero):
                raise ValueError(f"carrot planner parameter '{f.name}' must be {'>= 0' if allow_zero else '> 0'},"
                                 f" got {v!r}")
            ceiling = HARDWARE_CEILINGS.get(f.name)
            if ceiling is not None and v > ceiling:
                raise ValueError(f"carrot planner parameter '{f.name}' = {v} exceeds the A1 hardware ceiling "
                                 f"{ceiling}; refusing it")
        if self.turn_in_place_angle > math.pi:
            raise ValueError(f"carrot planner parameter 'turn_in_place_angle' must be <= pi, got "
                             f"{self.turn_in_place_angle}")
        if self.max_vy > 0 and self.max_ay == 0:
            raise ValueError("carrot planner parameter 'max_ay' must be > 0 when 'max_vy' > 0")

    @classmethod
    def from_dict(cls, data: dict[str, Any] | None, **defaults: Any) -> CarrotParams:
        """Build from a YAML mapping; unknown keys raise ValueError naming them. ``defaults`` sit under ``data``."""
        return dataclass_from_mapping(cls, dict(data or {}), "carrot planner", error=ValueError, defaults=defaults)

    @classmethod
    def from_model(cls, model: Any, **overrides: Any) -> CarrotParams:
        """Speed limits from a RobotModel (max_linear_speed, max_angular_speed), the rest default or overridden."""
        base = {"max_vx": float(model.max_linear_speed), "max_wz": float(model.max_angular_speed)}
        base["max_vy"] = min(cls.max_vy, base["max_vx"])
        return cls.from_dict(overrides, **base)

    def as_dict(self) -> dict[str, Any]:
        return asdict(self)


def _clamp(v: float, lim: float) -> float:
    return lim if v > lim else (-lim if v < -lim else v)


def _step_toward(current: float, target: float, max_delta: float) -> float:
    """Move ``current`` toward ``target`` by at most ``max_delta`` (the acceleration limit over one step)."""
    d = target - current
    if d > max_delta:
        return current + max_delta
    if d < -max_delta:
        return current - max_delta
    return target


class CarrotPlanner:
    """Path follower for one robot. ``set_path`` then call ``update(pose, now)`` every control period."""

    def __init__(self, params: CarrotParams | None = None):
        self.params = params or CarrotParams()
        self._last = Command(0.0, 0.0, 0.0, REACHED)
        self._last_time: float | None = None
        self._clear()

    # --- path -------------------------------------------------------------------------------------
    def _clear(self) -> None:
        self._line = PolylineCursor()   # the path, its arc length and the segment reached
        self._goal: Pose2D | None = None
        self._state = REACHED
        self._at_goal = False
        self._mode = ""
        self._ref_remaining = math.inf
        self._ref_heading = math.inf
        self._ref_time: float | None = None

    @property
    def state(self) -> str:
        return self._state

    @property
    def goal(self) -> Pose2D | None:
        return self._goal

    @property
    def path(self) -> np.ndarray:
        return np.column_stack([self._line.xs, self._line.ys]) if len(self._line) else np.zeros((0, 2))

    def set_path(self, path: np.ndarray | None, goal: Pose2D) -> None:
        """Follow ``path`` ((K, 2) points in the map frame, K may be 0) to ``goal``; the goal is appended."""
        pts = np.zeros((0, 2)) if path is None else np.asarray(path, dtype=float)
        if pts.size == 0:
            pts = np.zeros((0, 2))
        if pts.ndim != 2 or pts.shape[1] != 2:
            raise ValueError(f"path must be a (K, 2) array of points, got shape {pts.shape}")
        if not np.all(np.isfinite(pts)) or not all(math.isfinite(v) for v in (goal.x, goal.y, goal.yaw)):
            raise ValueError("path and goal must be finite")
        last_cmd, last_time = self._last, self._last_time
        self._clear()
        self._last, self._last_time = last_cmd, last_time  # keep continuity for the acceleration limit
        self._line = PolylineCursor(pts.tolist(), end=(goal.x, goal.y))
        self._goal = goal
        self._state = RUNNING

    def stop(self) -> None:
        """Drop the path and forget the current speed: the next update returns zero at once."""
        self._clear()
        self._last = Command(0.0, 0.0, 0.0, REACHED)

    # --- control ----------------------------------------------------------------------------------
    def update(self, pose: Pose2D, now: float) -> Command:
        """The command for this control step: body-frame velocities within every limit, and the state."""
        p = self.params
        dt = p.control_period if self._last_time is None else now - self._last_time
        if not dt > 0.0:
            dt = p.control_period if self._last_time is None else 0.0
        dt = min(dt, 10.0 * p.control_period)
        self._last_time = now

        if self._goal is None or self._state != RUNNING:
            return self._emit(0.0, 0.0, 0.0, dt, self._state, hard=True)

        goal = self._goal
        dist_goal = math.hypot(goal.x - pose.x, goal.y - pose.y)
        # hysteresis: once inside the position tolerance, stay in heading alignment unless pushed well out
        self._at_goal = inside_goal(self._at_goal, dist_goal, p.goal_tolerance_xy)

        if self._at_goal:
            yaw_err = wrap_angle(goal.yaw - pose.yaw) if p.align_final_heading else 0.0
            if abs(yaw_err) <= p.goal_tolerance_yaw:
                cmd = self._emit(0.0, 0.0, 0.0, dt, RUNNING)  # decelerate within the limits, then report
                if cmd.is_zero:
                    self._state = REACHED
                    cmd = self._emit(0.0, 0.0, 0.0, dt, REACHED, hard=True)
                return cmd
            self._progress("align", None, abs(yaw_err), now)
            if self._state == STUCK:
                return self._emit(0.0, 0.0, 0.0, dt, STUCK, hard=True)
            return self._emit(0.0, 0.0, self._turn_rate(yaw_err), dt, RUNNING)

        s, cross = self._line.project(pose.x, pose.y, p.lookahead)
        cx, cy = self._line.point_at(s + p.lookahead)
        # carrot in the body frame
        c, sn = math.cos(pose.yaw), math.sin(pose.yaw)
        dx, dy = cx - pose.x, cy - pose.y
        bx, by = c * dx + sn * dy, -sn * dx + c * dy
        bearing = math.atan2(by, bx) if (bx or by) else 0.0
        wz = self._turn_rate(bearing)

        remaining = (self._line.length - s) + cross  # distance still to go along the path
        if abs(bearing) > p.turn_in_place_angle:
            self._progress("turn", remaining, abs(bearing), now)
            if self._state == STUCK:
                return self._emit(0.0, 0.0, 0.0, dt, STUCK, hard=True)
            return self._emit(0.0, 0.0, wz, dt, RUNNING)

        self._progress("track", remaining, None, now)
        if self._state == STUCK:
            return self._emit(0.0, 0.0, 0.0, dt, STUCK, hard=True)
        # speed that can still stop at the goal with the available deceleration (no overshoot)
        v = stopping_speed(dist_goal - 0.5 * p.goal_tolerance_xy, p.max_vx, p.max_ax)
        norm = math.hypot(bx, by)
        ux, uy = (bx / norm, by / norm) if norm > 1e-12 else (1.0, 0.0)
        vx, vy = v * ux, v * uy
        if abs(vy) > p.max_vy:  # keep the direction when the sideways limit binds
            k = p.max_vy / abs(vy)
            vx, vy = vx * k, vy * k
        return self._emit(vx, vy, wz, dt, RUNNING)

    def _turn_rate(self, err: float) -> float:
        """Proportional yaw rate, capped so the angular deceleration limit can stop it at zero error."""
        p = self.params
        return braking_turn_rate(err, p.heading_gain, p.max_wz, p.max_aw)

    def _progress(self, mode: str, remaining: float | None, heading_err: float | None, now: float) -> None:
        """Lack-of-progress detection: within ``stuck_timeout`` the remaining distance must reach a new best by
        ``stuck_min_progress``, or (turning in place, aligning) the heading error of the current turn must drop
        by ``stuck_min_rotation``. Switching between tracking and turning is not progress in itself."""
        p = self.params
        if self._ref_time is None:
            self._ref_time = now
        progressed = False
        if remaining is not None:
            if remaining <= self._ref_remaining - p.stuck_min_progress:  # (always true on the first call)
                progressed = True
                self._ref_remaining = remaining
        if mode != self._mode:
            self._mode, self._ref_heading = mode, math.inf if heading_err is None else heading_err
        elif heading_err is not None and heading_err <= self._ref_heading - p.stuck_min_rotation:
            progressed = True
            self._ref_heading = heading_err
        if progressed:
            self._ref_time = now
        elif now - self._ref_time > p.stuck_timeout:
            self._state = STUCK

    def _emit(self, vx: float, vy: float, wz: float, dt: float, state: str, hard: bool = False) -> Command:
        """Clamp to the speed limits and (unless a hard stop) to the acceleration limits from the last command."""
        p = self.params
        vx, vy, wz = _clamp(vx, p.max_vx), _clamp(vy, p.max_vy), _clamp(wz, p.max_wz)
        if not hard:
            last = self._last
            vx = _step_toward(last.vx, vx, p.max_ax * dt)
            vy = _step_toward(last.vy, vy, p.max_ay * dt)
            wz = _step_toward(last.wz, wz, p.max_aw * dt)
        else:
            vx = vy = wz = 0.0
        cmd = Command(vx, vy, wz, state)
        self._last = cmd
        return cmd
