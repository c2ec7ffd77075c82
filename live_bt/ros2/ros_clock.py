"""Mission time from ROS 2's ``/clock`` (rosgraph_msgs/Clock), for processes that follow ``live-bt sim-ros``.

``now()`` is the newest /clock time received; ``advance(dt)`` waits (on wall time) until /clock has
passed the next tick, like WallClock keeps its rate. If /clock stops for ``stall_timeout`` wall
seconds, ``advance`` raises a LiveBtError instead of hanging forever.
"""

from __future__ import annotations

import time

from ..clock import Clock
from ..errors import LiveBtError
from .convert import time_from_msg


class RosClock(Clock):
    """See the module docstring; ``ros`` is a started live_bt.ros2.ros_node.RosNode."""

    def __init__(self, ros, topic: str = "/clock", stall_timeout: float = 20.0):
        # ROS messages: imported on use, so live_bt imports without ROS
        from rosgraph_msgs.msg import Clock as ClockMsg

        self._t: float | None = None
        self._wall = time.monotonic()
        self._next = 0.0
        self.stall_timeout = stall_timeout
        self._from_msg = time_from_msg
        ros.node.create_subscription(ClockMsg, topic, self._on_clock, 10)

    def _on_clock(self, msg) -> None:
        t = self._from_msg(msg.clock)
        if self._t is None or t >= self._t:
            self._t, self._wall = t, time.monotonic()

    @property
    def started(self) -> bool:
        return self._t is not None

    def now(self) -> float:
        return 0.0 if self._t is None else self._t

    def wait_started(self, timeout: float) -> bool:
        end = time.monotonic() + timeout
        while self._t is None and time.monotonic() < end:
            time.sleep(0.01)
        return self._t is not None

    def advance(self, dt: float) -> None:
        if dt < 0:
            raise ValueError("a clock cannot go backwards")
        self._next = max(self._next + dt, self.now())
        while self.now() < self._next - 1e-9:
            if time.monotonic() - self._wall > self.stall_timeout:
                raise LiveBtError(f"no /clock for {self.stall_timeout:.0f} s: is `live-bt sim-ros` running?")
            time.sleep(0.002)
