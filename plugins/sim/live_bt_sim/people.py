"""People walking along their routes: dynamic obstacles for the lidar (the paper's DFs) and for collisions.

A closed route (last waypoint = first) is walked round and round, an open one back and forth. Each
person starts at a seeded random point of the route. People yield: someone whose next step would come
closer than ``yield_gap`` to a robot's footprint waits, so only a moving robot can bump into a person;
after waiting ``patience`` seconds they turn back along their route (no stand-off with a waiting robot).
"""

from __future__ import annotations

import bisect
import math

import numpy as np


class Walker:
    """One person on a polyline route."""

    def __init__(self, name: str, route, speed: float, radius: float, rng: np.random.Generator):
        pts = np.asarray(route, dtype=float).reshape(-1, 2)
        if len(pts) < 2 or speed < 0 or radius <= 0:
            raise ValueError(f"person '{name}': need a route of >= 2 points, speed >= 0 and radius > 0")
        self.name, self.speed, self.radius = name, float(speed), float(radius)
        closed = np.allclose(pts[0], pts[-1])
        if not closed:  # back and forth = round a closed there-and-back route
            pts = np.vstack([pts, pts[-2::-1]])
        self._pts = pts
        seg = np.hypot(*np.diff(pts, axis=0).T)
        self._cum = [0.0, *np.cumsum(seg).tolist()]
        self._xy = pts.tolist()
        self.length = float(self._cum[-1])
        self.s = float(rng.uniform(0.0, self.length)) if self.length > 0 else 0.0
        self.x, self.y = self._at(self.s)
        self.direction = 1.0   # +1 along the route, -1 back
        self.waited = 0.0

    def _at(self, s: float) -> tuple[float, float]:
        xy = self._xy
        if self.length <= 0:
            return xy[0][0], xy[0][1]
        s %= self.length
        i = min(bisect.bisect_right(self._cum, s) - 1, len(xy) - 2)
        seg = self._cum[i + 1] - self._cum[i]
        t = 0.0 if seg <= 0 else (s - self._cum[i]) / seg
        p, q = xy[i], xy[i + 1]
        return p[0] + t * (q[0] - p[0]), p[1] + t * (q[1] - p[1])

    def step(self, dt: float, robots, yield_gap: float, patience: float = 4.0) -> None:
        """Walk dt seconds on, unless that brings the person within ``yield_gap`` of a robot (x, y, r);
        after ``patience`` seconds of waiting, turn back."""
        if self.speed == 0 or self.length <= 0:
            return
        s_new = self.s + self.direction * self.speed * dt
        nx, ny = self._at(s_new)
        for rx, ry, rr in robots:
            gap = math.hypot(nx - rx, ny - ry) - rr - self.radius
            if gap < yield_gap and gap < math.hypot(self.x - rx, self.y - ry) - rr - self.radius:
                self.waited += dt  # would get closer to a robot that is already near: wait
                if self.waited >= patience:
                    self.direction, self.waited = -self.direction, 0.0
                return
        self.waited = 0.0
        self.s = s_new % self.length
        self.x, self.y = nx, ny


class Crowd:
    """Everyone in the world; ``circles`` is their (P, 3) x, y, radius array after the last step."""

    def __init__(self, people, rng: np.random.Generator, yield_gap: float = 0.3):
        self.walkers = [Walker(p.name, p.route, p.speed, p.radius, rng) for p in people]
        self.yield_gap = yield_gap
        self.circles = np.zeros((len(self.walkers), 3))
        self._refresh()

    def _refresh(self) -> None:
        for i, w in enumerate(self.walkers):
            self.circles[i] = (w.x, w.y, w.radius)

    def clear_of(self, robots: list[tuple[float, float, float]], gap: float = 0.3) -> None:
        """Move anyone overlapping a robot (x, y, r) on along their route until clear (start-up only)."""
        for w in self.walkers:
            for _ in range(int(w.length / 0.05) + 1):
                if all(math.hypot(w.x - rx, w.y - ry) > rr + w.radius + gap for rx, ry, rr in robots):
                    break
                w.s = (w.s + 0.05) % w.length
                w.x, w.y = w._at(w.s)
        self._refresh()

    def step(self, dt: float, robots: list[tuple[float, float, float]]) -> None:
        for w in self.walkers:
            w.step(dt, robots, self.yield_gap)
        self._refresh()
