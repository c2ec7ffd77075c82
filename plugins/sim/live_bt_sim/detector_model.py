"""The object detector's per-frame behaviour, after what the paper saw go wrong with the real one.

For a target at range d whose silhouette is a fraction f inside the FoV and unoccluded, seen while
the robot turns at w rad/s, one frame detects it with probability

    p = p_max * g_range(d) * g_vis(f) * g_turn(w) * (1 - glare)
    g_range = 1 for d <= full_range, falling linearly to 0 at max_range
    g_vis   = min(1, f / full_visible)                       (partial object views)
    g_turn  = 1 if |w| <= turn_threshold else turn_factor    ("the robot turns too quickly")

and the glare term is a small per-frame miss (reflections of the sun). A hit reports the target's
position with noise that grows with range.
"""

from __future__ import annotations

from .config import DetectorParams


class DetectorModel:
    """Detection probability and position noise of one robot's detector."""

    def __init__(self, params: DetectorParams, max_range: float):
        if max_range <= 0:
            raise ValueError(f"camera max_range must be > 0, got {max_range}")
        self.params = params
        self.max_range = float(max_range)

    def range_factor(self, distance: float) -> float:
        p = self.params
        full = min(p.full_range, self.max_range)
        if distance <= full:
            return 1.0
        if distance >= self.max_range:
            return 0.0
        return (self.max_range - distance) / (self.max_range - full)

    def visibility_factor(self, fraction: float) -> float:
        return min(1.0, max(0.0, fraction) / self.params.full_visible)

    def turn_factor(self, turn_rate: float) -> float:
        p = self.params
        return 1.0 if abs(turn_rate) <= p.turn_threshold else p.turn_factor

    def probability(self, distance: float, fraction: float, turn_rate: float) -> float:
        """Per-frame detection probability (the module docstring's formula)."""
        p = self.params
        return (p.p_max * self.range_factor(distance) * self.visibility_factor(fraction)
                * self.turn_factor(turn_rate) * (1.0 - p.glare))

    def position_std(self, distance: float) -> float:
        p = self.params
        return p.pos_noise + p.pos_noise_per_m * max(0.0, distance)

