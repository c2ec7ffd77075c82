"""A lidar for the emulated A1 base: ray cast on the world (map, clutter, the run's targets) at the base's pose.

Only for demos and tests with the emulator (whose odometry has no drift, so it is the true pose); on
the robot, scans come from its own lidar driver. Seeded Gaussian range noise; beams without a return
read inf and a small random fraction drops out as NaN, as a real LaserScan does.
"""

from __future__ import annotations

import numpy as np

from live_bt.geometry import Pose2D
from live_bt.maps.raycast import RayCaster
from live_bt.robot import LidarModel
from live_bt.scan import LaserScan, beam_angles


class EmulatedLidar:
    """Scans of ``model`` (fov, beams, ranges, noise, dropout, rate) against fixed segments (N, 4)."""

    def __init__(self, model: LidarModel, segments: np.ndarray, rng: np.random.Generator, frame_id: str = "laser"):
        if model.beams < 1 or model.range_max <= model.range_min or model.rate <= 0:
            raise ValueError(f"bad lidar model {model}: need beams >= 1, range_max > range_min, rate > 0")
        self.model, self.rng, self.frame_id = model, rng, frame_id
        self.caster = RayCaster(np.asarray(segments, dtype=float).reshape(-1, 4))
        self.angle_min, self.angle_increment = beam_angles(model.fov, model.beams)
        self.local_angles = self.angle_min + self.angle_increment * np.arange(model.beams)
        self.period = 1.0 / model.rate
        self._next = -np.inf
        self.last: LaserScan | None = None

    def due(self, now: float) -> bool:
        return now + 1e-9 >= self._next

    def scan(self, pose: Pose2D, stamp: float) -> LaserScan:
        """The scan read at ``pose`` (map frame) at ``stamp``; also kept as ``last``."""
        m = self.model
        self._next = max(self._next + self.period, stamp) if np.isfinite(self._next) else stamp + self.period
        r, idx = self.caster.cast(pose.x, pose.y, self.local_angles + pose.yaw, m.range_min, m.range_max)
        n = len(r)
        hit = idx >= 0
        out = np.where(hit, r + m.noise_std * self.rng.standard_normal(n), np.inf)
        out = np.where(hit, np.clip(out, m.range_min, np.nextafter(m.range_max, 0.0)), out)
        out[self.rng.random(n) < m.dropout] = np.nan
        self.last = LaserScan(angle_min=self.angle_min, angle_increment=self.angle_increment, range_min=m.range_min,
                              range_max=m.range_max, ranges=out.astype(np.float32), stamp=stamp,
                              frame_id=self.frame_id, scan_time=self.period)
        return self.last
