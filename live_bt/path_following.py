"""What local path followers share: a polyline cursor (projection, carrot point) and the braking limits.

Used by the A1's carrot planner and the simulator's omnidirectional follower. Pure Python (lists and
math, no numpy): followers call it every control step for every robot, far faster than real time.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Sequence


class PolylineCursor:
    """A path as a polyline with arc length, and the segment a follower has reached on it.

    ``points`` (x, y) pairs, then ``end`` if given; consecutive points closer than 1 nm are merged.
    ``xs``, ``ys`` are the vertices, ``cum`` the arc length at each vertex, ``seg`` the current segment.
    """

    def __init__(self, points: Iterable[Sequence[float]] = (), end: Sequence[float] | None = None):
        xs: list[float] = []
        ys: list[float] = []
        for x, y in list(points) + ([] if end is None else [end]):
            if not xs or math.hypot(x - xs[-1], y - ys[-1]) > 1e-9:
                xs.append(x)
                ys.append(y)
        cum = [0.0] if xs else []
        for i in range(1, len(xs)):
            cum.append(cum[-1] + math.hypot(xs[i] - xs[i - 1], ys[i] - ys[i - 1]))
        self.xs, self.ys, self.cum = xs, ys, cum
        self.seg = 0

    def __len__(self) -> int:
        return len(self.xs)

    @property
    def length(self) -> float:
        """Arc length of the whole polyline (0 when it has fewer than two vertices)."""
        return self.cum[-1] if self.cum else 0.0

    def project(self, px: float, py: float, lookahead: float) -> tuple[float, float]:
        """Arc length of the path point nearest (px, py), and the distance to it.

        The search starts at the current segment and ends past ``2 lookahead + 1`` m of arc beyond its
        start; the segment index only moves forward, so a path that comes back near itself is not short-cut.
        """
        xs, ys, cum = self.xs, self.ys, self.cum
        n = len(xs)
        if n == 1:
            return 0.0, math.hypot(px - xs[0], py - ys[0])
        best_s, best_d, best_i = 0.0, math.inf, self.seg
        horizon = cum[self.seg] + 2.0 * lookahead + 1.0
        i = self.seg
        while i < n - 1:
            ax, ay = xs[i], ys[i]
            dx, dy = xs[i + 1] - ax, ys[i + 1] - ay
            l2 = dx * dx + dy * dy
            t = ((px - ax) * dx + (py - ay) * dy) / l2 if l2 > 0.0 else 0.0
            t = 0.0 if t < 0.0 else (1.0 if t > 1.0 else t)
            d = math.hypot(px - (ax + t * dx), py - (ay + t * dy))
            if d < best_d - 1e-12:
                best_d, best_i = d, i
                best_s = cum[i] + t * (cum[i + 1] - cum[i])
            if cum[i] > horizon:
                break
            i += 1
        self.seg = best_i
        return best_s, best_d

    def point_at(self, s: float) -> tuple[float, float]:
        """The path point at arc length ``s`` (from the current segment on; the end point beyond the end)."""
        xs, ys, cum = self.xs, self.ys, self.cum
        if s >= cum[-1]:
            return xs[-1], ys[-1]
        i = self.seg
        while i < len(xs) - 2 and cum[i + 1] < s:
            i += 1
        seg_len = cum[i + 1] - cum[i]
        t = 0.0 if seg_len <= 0 else (s - cum[i]) / seg_len
        return xs[i] + t * (xs[i + 1] - xs[i]), ys[i] + t * (ys[i + 1] - ys[i])


def stopping_speed(distance: float, max_speed: float, max_accel: float) -> float:
    """The speed that can still stop within ``distance`` at deceleration ``max_accel``: min(v_max, sqrt(2 a d))."""
    return min(max_speed, math.sqrt(2.0 * max_accel * max(distance, 0.0)))


def braking_turn_rate(err: float, gain: float, max_rate: float, max_accel: float) -> float:
    """Proportional yaw rate ``gain * err``, capped at ``max_rate`` and so the angular deceleration can stop it."""
    w = min(abs(gain * err), max_rate, math.sqrt(2.0 * max_accel * abs(err)))
    return math.copysign(w, err)


def inside_goal(was_inside: bool, distance: float, tolerance: float) -> bool:
    """Goal-position hysteresis: enter within ``tolerance``, leave only beyond twice that."""
    if was_inside:
        return not distance > 2.0 * tolerance
    return distance <= tolerance
