"""One clock for everything that waits or rates: sim time in simulation, wall time on robots.

Reading the same clock everywhere makes a simulated run reproducible from its seed and lets the
executive run faster than real time.
"""

from __future__ import annotations

import time
from collections.abc import Callable


class Clock:
    """Interface: ``now()`` in seconds; ``advance(dt)`` moves time on by dt (sleeps on a wall clock)."""

    def now(self) -> float:
        raise NotImplementedError

    def advance(self, dt: float) -> None:
        raise NotImplementedError


class SimClock(Clock):
    """A clock that only moves when told to; listeners (the simulated world) step with it."""

    def __init__(self, start: float = 0.0):
        self._t = float(start)
        self._listeners: list[Callable[[float, float], None]] = []

    def now(self) -> float:
        return self._t

    def on_advance(self, listener: Callable[[float, float], None]) -> None:
        """Call ``listener(t_new, dt)`` after every advance (the simulator steps its physics here)."""
        self._listeners.append(listener)

    def advance(self, dt: float) -> None:
        if dt < 0:
            raise ValueError("a clock cannot go backwards")
        self._t += dt
        for listener in self._listeners:
            listener(self._t, dt)


class WallClock(Clock):
    """Real time (monotonic), for runs on hardware; ``advance`` sleeps so the tick rate is kept."""

    def __init__(self):
        self._t0 = time.monotonic()
        self._next = self._t0

    def now(self) -> float:
        return time.monotonic() - self._t0

    def advance(self, dt: float) -> None:
        self._next = max(self._next + dt, time.monotonic())
        delay = self._next - time.monotonic()
        if delay > 0:
            time.sleep(delay)
