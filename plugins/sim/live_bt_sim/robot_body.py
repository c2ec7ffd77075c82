"""Kinematics of the simulated bases: the HSR's omnidirectional base and the A1's legged, mostly-forward gait.

A body keeps the true pose and body-frame velocity; ``step`` moves the velocity toward the command
within acceleration limits, clamps it to the speed limits and integrates over dt (exact arc for a
constant twist). Pure Python scalars: it runs once per robot per physics step.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from live_bt.geometry import Pose2D, wrap_angle


@dataclass(frozen=True)
class BodyLimits:
    """Speed (m/s, rad/s) and acceleration (m/s^2, rad/s^2) limits of a base."""

    max_vx: float
    max_vy: float
    max_wz: float
    max_acc: float
    max_ang_acc: float

    @classmethod
    def for_model(cls, model) -> BodyLimits:
        v, w = float(model.max_linear_speed), float(model.max_angular_speed)
        if model.kind == "a1":
            # a trotting quadruped side-steps slowly and accelerates briskly
            return cls(max_vx=v, max_vy=0.5 * v, max_wz=w, max_acc=1.0, max_ang_acc=2.0)
        # omnidirectional base: the same speed in every direction
        return cls(max_vx=v, max_vy=v, max_wz=w, max_acc=0.6, max_ang_acc=2.0)


def _toward(cur: float, target: float, step: float) -> float:
    d = target - cur
    return target if abs(d) <= step else cur + math.copysign(step, d)


class Body:
    """A planar rigid body: true pose (x, y, yaw) and body-frame twist (vx, vy, wz)."""

    def __init__(self, pose: Pose2D, limits: BodyLimits):
        self.x, self.y, self.yaw = float(pose.x), float(pose.y), float(pose.yaw)
        self.vx = self.vy = self.wz = 0.0
        self.limits = limits

    @property
    def pose(self) -> Pose2D:
        return Pose2D(self.x, self.y, self.yaw)

    def halt(self) -> None:
        self.vx = self.vy = self.wz = 0.0

    def step(self, cmd_vx: float, cmd_vy: float, cmd_wz: float, dt: float) -> tuple[float, float]:
        """Apply a body-frame command for dt; returns (distance travelled, signed angle turned)."""
        lim = self.limits
        cmd_vx = max(-lim.max_vx, min(lim.max_vx, cmd_vx))
        cmd_vy = max(-lim.max_vy, min(lim.max_vy, cmd_vy))
        cmd_wz = max(-lim.max_wz, min(lim.max_wz, cmd_wz))
        self.vx = _toward(self.vx, cmd_vx, lim.max_acc * dt)
        self.vy = _toward(self.vy, cmd_vy, lim.max_acc * dt)
        self.wz = _toward(self.wz, cmd_wz, lim.max_ang_acc * dt)
        vx, vy, wz = self.vx, self.vy, self.wz
        dth = wz * dt
        # exact integration of a constant twist: displacement in the body frame at the start of the step
        if abs(dth) < 1e-9:
            lx, ly = vx * dt, vy * dt
        else:
            s, c1 = math.sin(dth) / wz, (1.0 - math.cos(dth)) / wz
            lx, ly = s * vx - c1 * vy, c1 * vx + s * vy
        c, sn = math.cos(self.yaw), math.sin(self.yaw)
        self.x += c * lx - sn * ly
        self.y += sn * lx + c * ly
        self.yaw = wrap_angle(self.yaw + dth)
        return math.hypot(vx, vy) * dt, dth

    def undo_translation(self, x: float, y: float) -> None:
        """Put the body back at (x, y) and stop its translation (it pushed against an obstacle)."""
        self.x, self.y = x, y
        self.vx = self.vy = 0.0
