"""Simulated 2D lidar: analytic ray cast from the true pose against walls, clutter, targets, people and robots.

Static geometry goes through live_bt.maps.raycast.RayCaster (built once per world); moving discs (people,
other robots) are intersected per scan. Hits get Gaussian range noise; beams without a return read
inf and a small random fraction drops out as NaN, as a real LaserScan does.
"""

from __future__ import annotations

import numpy as np

from live_bt.maps.raycast import RayCaster
from live_bt.robot import LidarModel
from live_bt.scan import LaserScan, beam_angles

from .kernels import circle_ranges, finish_scan

# Range noise and dropouts come from pools of standard normals and uniforms (redrawn every _POOL_USES
# scans) read from a random offset per scan: exact marginals (N(0, noise_std^2), P(dropout)) at a
# fraction of the cost of fresh draws for every beam.
_POOL = 1 << 16
_POOL_USES = 512


class LidarSim:
    """One robot's lidar (model from the mission YAML), mounted at the robot's centre facing forward."""

    def __init__(self, model: LidarModel, caster: RayCaster, rng: np.random.Generator, frame_id: str = "laser"):
        if model.beams < 1 or model.range_max <= model.range_min or model.rate <= 0:
            raise ValueError(f"bad lidar model {model}: need beams >= 1, range_max > range_min, rate > 0")
        self.model = model
        self.caster = caster
        self.rng = rng
        self.frame_id = frame_id
        self.angle_min, self.angle_increment = beam_angles(model.fov, model.beams)
        self.local_angles = self.angle_min + self.angle_increment * np.arange(model.beams)
        self._rmax_reading = np.nextafter(model.range_max, 0.0)
        self.last_index: np.ndarray | None = None  # what each beam of the last scan hit (truth, for tests)
        self._pool = self._upool = np.zeros(0)
        self._uses = _POOL_USES

    def true_ranges(self, x: float, y: float, yaw: float, circles: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Noise-free ranges and what they hit: segment index, -2 - m for circle m, -1 for nothing."""
        m = self.model
        world = self.local_angles + yaw
        r, idx = self.caster.cast(x, y, world, m.range_min, m.range_max)
        circle_ranges(x, y, world, circles, m.range_max, r, idx)
        return r, idx

    def scan(self, x: float, y: float, yaw: float, circles: np.ndarray, stamp: float) -> LaserScan:
        """The scan a lidar at the true pose (x, y, yaw) reads at time ``stamp``."""
        m = self.model
        r, idx = self.true_ranges(x, y, yaw, circles)
        n = len(r)
        rng = self.rng
        if self._uses >= _POOL_USES:
            self._pool = rng.standard_normal(_POOL + n)
            self._upool = rng.random(_POOL + n)
            self._offsets = rng.integers(_POOL, size=(_POOL_USES, 2)).tolist()
            self._uses = 0
        a, b = self._offsets[self._uses]
        self._uses += 1
        out = np.empty(n, dtype=np.float32)
        finish_scan(r, idx, self._pool[a:a + n], self._upool[b:b + n], m.noise_std, m.dropout, m.range_min,
                    self._rmax_reading, out)
        self.last_index = idx
        return LaserScan(angle_min=self.angle_min, angle_increment=self.angle_increment, range_min=m.range_min,
                         range_max=m.range_max, ranges=out, stamp=stamp, frame_id=self.frame_id,
                         scan_time=1.0 / m.rate)
