"""The paper's failure modes as mechanics: contact (HSR e-stop), falls of the legged base, loss of comms.

- Contact: the TRUE footprint (a disc) touches a wall, furniture, clutter, a target, a person or another
  robot. Navigation steers by the drifting estimate, so contacts follow from drift on long paths.
- Fall: a per-metre hazard, P(fall within ds) = 1 - exp(-lambda ds).
- Freeze: from ``freeze_at`` the robot stops answering; after ``comms_timeout`` of silence it is lost.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .kernels import nearest_segment, touching


class ContactSensor:
    """Contact of a disc with the world's static segments (each labelled) or with moving discs."""

    def __init__(self, segments: np.ndarray, labels: list[str]):
        self.segments = np.ascontiguousarray(np.asarray(segments, dtype=np.float64).reshape(-1, 4))
        if len(labels) != len(self.segments):
            raise ValueError("one label per segment")
        self.labels = labels

    def clearance(self, x: float, y: float) -> tuple[float, int]:
        """Distance from the point to the nearest static segment, and that segment's row."""
        if not len(self.segments):
            return math.inf, -1
        return nearest_segment(float(x), float(y), self.segments)

    def touching(self, x: float, y: float, radius: float, discs: np.ndarray, disc_labels: list[str]) -> str | None:
        """What a disc of ``radius`` at (x, y) touches (a label), or None."""
        k = touching(float(x), float(y), float(radius), self.segments, discs)
        if k == -1:
            return None
        return self.labels[k] if k >= 0 else disc_labels[-2 - k]


class FallHazard:
    """Falls with a constant hazard per metre walked."""

    def __init__(self, per_metre: float, rng: np.random.Generator):
        if per_metre < 0:
            raise ValueError(f"fall_hazard_per_m must be >= 0, got {per_metre}")
        self.per_metre = float(per_metre)
        self.rng = rng

    def falls(self, ds: float) -> bool:
        """Whether the robot falls while walking ds metres (one draw per moving step)."""
        if self.per_metre <= 0 or ds <= 0:
            return False
        return bool(self.rng.random() < -math.expm1(-self.per_metre * ds))


@dataclass(frozen=True)
class CommsFault:
    """An injected freeze: silent from ``freeze_at`` (None: never), lost ``timeout`` seconds later."""

    freeze_at: float | None
    timeout: float

    def frozen(self, t: float) -> bool:
        return self.freeze_at is not None and t >= self.freeze_at

    def lost(self, t: float) -> bool:
        return self.freeze_at is not None and t >= self.freeze_at + self.timeout
