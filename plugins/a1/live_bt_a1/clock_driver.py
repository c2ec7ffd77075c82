"""Runs a periodic step on the mission clock: on every SimClock advance in simulation, in a thread on wall time."""

from __future__ import annotations

import threading
from collections.abc import Callable

from live_bt.clock import Clock


class ClockDriver:
    """Call ``step(now)`` at about ``rate`` Hz of mission time until ``close()``.

    On a clock with ``on_advance`` (SimClock) the step runs inside the clock's advance, at most once per
    advance and only when a period has elapsed, so it is deterministic and faster than real time. On any
    other clock (WallClock) a daemon thread ticks it.
    """

    def __init__(self, clock: Clock, rate: float, step: Callable[[float], None], name: str = "a1"):
        if not rate > 0:
            raise ValueError(f"control rate must be > 0 Hz, got {rate!r}")
        self.clock, self.period, self._step = clock, 1.0 / rate, step
        self._closed = False
        self._next = clock.now()
        self._thread: threading.Thread | None = None
        self._stop = threading.Event()
        self.errors = 0
        self.last_error: BaseException | None = None
        if hasattr(clock, "on_advance"):
            clock.on_advance(self._on_advance)
        else:
            self._thread = threading.Thread(target=self._run, name=f"{name}-control", daemon=True)
            self._thread.start()

    def _on_advance(self, now: float, dt: float) -> None:
        if self._closed or now + 1e-12 < self._next:
            return
        self._next = max(self._next + self.period, now)
        self._step(now)

    def _run(self) -> None:
        while not self._stop.wait(self.period):
            try:
                self._step(self.clock.now())
            except Exception as exc:  # keep ticking: the step's own safety (stale odometry -> zero) still applies
                self.errors += 1
                self.last_error = exc

    @property
    def threaded(self) -> bool:
        return self._thread is not None

    def close(self) -> None:
        self._closed = True
        self._stop.set()
        if self._thread is not None and self._thread is not threading.current_thread():
            self._thread.join(timeout=2.0)
