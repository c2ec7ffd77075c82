"""The A1's safety layer: the last word on every command sent to the base. No configuration turns it off.

Speed and acceleration are clamped to limits that are themselves checked against the hardware ceilings;
a pose/odometry older than the stale timeout, a lost base link, an e-stop or a non-finite command all
give zero at once. Stopping (a zero command) is always allowed immediately.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from .carrot_planner import HARDWARE_CEILINGS, CarrotParams
from .config import from_mapping, positive

STALE_TIMEOUT_CEILING = 1.0  # s: odometry older than this is never trusted, whatever the config says


@dataclass(frozen=True)
class SafetyLimits:
    """Speed (m/s, rad/s) and acceleration limits, and how old odometry may be (s)."""

    max_vx: float = 0.6
    max_vy: float = 0.3
    max_wz: float = 1.0
    max_ax: float = 1.0
    max_ay: float = 0.5
    max_aw: float = 2.0
    stale_timeout: float = 0.25
    control_period: float = 0.05

    def __post_init__(self):
        for key, ceiling in HARDWARE_CEILINGS.items():
            v = getattr(self, key)
            if key in ("max_vy", "max_ay") and v == 0:
                continue
            positive("safety", key, v, ceiling)
        positive("safety", "stale_timeout", self.stale_timeout, STALE_TIMEOUT_CEILING)
        positive("safety", "control_period", self.control_period, STALE_TIMEOUT_CEILING)

    @classmethod
    def from_planner(cls, params: CarrotParams, stale_timeout: float = 0.25) -> SafetyLimits:
        """The same limits the planner was given (validated again here, independently)."""
        return cls(params.max_vx, params.max_vy, params.max_wz, params.max_ax, params.max_ay, params.max_aw,
                   stale_timeout, params.control_period)

    @classmethod
    def from_dict(cls, data) -> SafetyLimits:
        return from_mapping(cls, data, "safety")


def _clamp(v: float, lim: float) -> float:
    return max(-lim, min(lim, v))


class SafetyLayer:
    """Filter every command through ``command(...)``; ``estop()`` latches zero until ``reset_estop()``."""

    def __init__(self, limits: SafetyLimits | None = None):
        self.limits = limits or SafetyLimits()
        self._last = (0.0, 0.0, 0.0)
        self._last_time: float | None = None
        self._estopped = False
        self.zeroed: dict[str, int] = {"stale": 0, "link": 0, "estop": 0, "nonfinite": 0}

    @property
    def estopped(self) -> bool:
        return self._estopped

    @property
    def last(self) -> tuple[float, float, float]:
        return self._last

    def estop(self) -> tuple[float, float, float]:
        """Latch the e-stop: every command is zero from now on, starting with the one returned."""
        self._estopped = True
        return self.stop()

    def reset_estop(self) -> None:
        self._estopped = False

    def stop(self) -> tuple[float, float, float]:
        """Zero at once (no deceleration ramp)."""
        self._last = (0.0, 0.0, 0.0)
        return self._last

    def command(self, vx: float, vy: float, wz: float, now: float, odom_stamp: float | None,
                link_alive: bool = True) -> tuple[float, float, float]:
        """The command that may be sent at ``now``, given the wish (vx, vy, wz) and the odometry's age."""
        L = self.limits
        dt = L.control_period if self._last_time is None else now - self._last_time
        dt = max(0.0, min(dt, 10.0 * L.control_period))
        self._last_time = now
        if self._estopped:
            self.zeroed["estop"] += 1
            return self.stop()
        if odom_stamp is None or not now - odom_stamp <= L.stale_timeout:
            self.zeroed["stale"] += 1
            return self.stop()
        if not link_alive:
            self.zeroed["link"] += 1
            return self.stop()
        if not all(math.isfinite(v) for v in (vx, vy, wz)):
            self.zeroed["nonfinite"] += 1
            return self.stop()
        if vx == 0.0 and vy == 0.0 and wz == 0.0:
            return self.stop()
        lx, ly, lw = self._last
        vx = _clamp(vx, L.max_vx)
        vy = _clamp(vy, L.max_vy)
        wz = _clamp(wz, L.max_wz)
        vx = lx + _clamp(vx - lx, L.max_ax * dt)
        vy = ly + _clamp(vy - ly, L.max_ay * dt)
        wz = lw + _clamp(wz - lw, L.max_aw * dt)
        self._last = (vx, vy, wz)
        return self._last
