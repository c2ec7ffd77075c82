"""Localization error that grows with distance travelled: what the robot believes is the truth plus it.

Per physics step with ds metres travelled along heading theta and dpsi radians turned:

    e_xy  += N(0, s_xy^2 ds) (each axis) + e_yaw * ds * (-sin theta, cos theta)   (bent dead reckoning)
    e_yaw += N(0, s_yaw^2 ds + s_turn^2 |dpsi|)
    e     *= exp(-dt / tau)                                                       (partial map matching)

so a longer path drifts more (the paper's explanation of the HSR navigation failures on the longer
Visual CPP paths), and a robot standing still slowly re-localizes.
"""

from __future__ import annotations

import math

import numpy as np

from live_bt.geometry import Pose2D, wrap_angle

from .config import DriftParams


class NormalStream:
    """Standard normals drawn from a Generator in blocks (cheap scalar draws, same sequence every run)."""

    def __init__(self, rng: np.random.Generator, block: int = 4096):
        self._rng, self._block = rng, block
        self._buf = rng.standard_normal(block).tolist()
        self._i = 0

    def next(self) -> float:
        if self._i >= self._block:
            self._buf = self._rng.standard_normal(self._block).tolist()
            self._i = 0
        v = self._buf[self._i]
        self._i += 1
        return v


class LocalizationDrift:
    """The error (ex, ey, eyaw) of a robot's pose estimate, in the map frame."""

    def __init__(self, params: DriftParams, rng: np.random.Generator):
        self.params = params
        self._n = NormalStream(rng)
        self.ex = self.ey = self.eyaw = 0.0

    def update(self, ds: float, dpsi: float, heading: float, dt: float) -> None:
        """Advance the error over one step of ``ds`` m along ``heading`` and ``dpsi`` rad of turning."""
        p, n = self.params, self._n
        if ds > 0.0:
            sq = math.sqrt(ds)
            self.ex += p.xy_per_sqrt_m * sq * n.next() - math.sin(heading) * self.eyaw * ds
            self.ey += p.xy_per_sqrt_m * sq * n.next() + math.cos(heading) * self.eyaw * ds
            self.eyaw += p.yaw_per_sqrt_m * sq * n.next()
        if dpsi != 0.0:
            self.eyaw += p.yaw_per_sqrt_rad * math.sqrt(abs(dpsi)) * n.next()
        if math.isfinite(p.correction_tau):
            k = math.exp(-dt / p.correction_tau)
            self.ex *= k
            self.ey *= k
            self.eyaw *= k

    def estimate(self, x: float, y: float, yaw: float) -> Pose2D:
        """The pose estimate of a robot truly at (x, y, yaw)."""
        return Pose2D(x + self.ex, y + self.ey, wrap_angle(yaw + self.eyaw))

    @property
    def position_error(self) -> float:
        return math.hypot(self.ex, self.ey)
