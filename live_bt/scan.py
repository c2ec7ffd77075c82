"""LaserScan with the field names of sensor_msgs/LaserScan, plus conversion to points."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .geometry import Pose2D


@dataclass
class LaserScan:
    """A planar scan in ROS terms; ``ranges`` is float32, NaN or inf for no return."""

    angle_min: float
    angle_increment: float
    range_min: float
    range_max: float
    ranges: np.ndarray
    stamp: float = 0.0
    frame_id: str = "laser"
    angle_max: float = field(default=float("nan"))
    time_increment: float = 0.0
    scan_time: float = 0.0
    intensities: np.ndarray | None = None

    def __post_init__(self) -> None:
        self.ranges = np.asarray(self.ranges, dtype=np.float32)
        if np.isnan(self.angle_max):
            self.angle_max = self.angle_min + self.angle_increment * (len(self.ranges) - 1)

    @property
    def angles(self) -> np.ndarray:
        """Beam angles in the sensor frame."""
        return self.angle_min + self.angle_increment * np.arange(len(self.ranges))

    def valid_mask(self) -> np.ndarray:
        """Finite readings strictly inside (range_min, range_max): min/max-range returns carry no point."""
        r = self.ranges
        return np.isfinite(r) & (r > self.range_min) & (r < self.range_max)

    def local_points(self, mask: np.ndarray | None = None) -> np.ndarray:
        """Endpoints (N, 2) in the sensor frame for the beams in ``mask`` (default: valid ones)."""
        m = self.valid_mask() if mask is None else mask
        a = self.angles[m]
        r = self.ranges[m].astype(float)
        return np.column_stack([r * np.cos(a), r * np.sin(a)])

    def world_points(self, pose: Pose2D, mask: np.ndarray | None = None) -> np.ndarray:
        """Endpoints transformed by the sensor pose into the map frame."""
        return pose.transform_points(self.local_points(mask))


def beam_angles(fov: float, beams: int) -> tuple[float, float]:
    """angle_min and angle_increment of ``beams`` beams spread evenly over ``fov`` radians, centred."""
    if beams < 2:
        return 0.0, 0.0
    full_circle = abs(fov - 2 * np.pi) < 1e-9
    inc = fov / beams if full_circle else fov / (beams - 1)
    return -fov / 2.0, inc
