"""What the A1 plugin needs from a base, whatever the transport: velocity out; odometry, status, liveness in.

Adapters (CAN, ROS 2) implement ``BaseAdapter``; ``live_bt_a1.adapters.make_adapter`` picks one from the
plugin's config.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from dataclasses import dataclass

from .can_codec import TERMINAL_FAULTS


@dataclass(frozen=True)
class Odometry:
    """Base odometry in its odom frame (starts at 0, 0, 0 at power-up), received at ``stamp`` (mission clock)."""

    x: float
    y: float
    yaw: float
    vx: float = 0.0
    vy: float = 0.0
    wz: float = 0.0
    stamp: float = 0.0


@dataclass(frozen=True)
class BaseStatus:
    """Locomotion mode (IDLE, WALKING, FALLEN, FAULT, ESTOP), fault bits, battery (%), received at ``stamp``."""

    mode: str
    faults: int = 0
    battery: float = 100.0
    stamp: float = 0.0

    @property
    def fell(self) -> bool:
        """The base cannot walk on: fallen, or a terminal fault (FailureReason.FELL)."""
        return self.mode in ("FALLEN", "FAULT") or bool(self.faults & TERMINAL_FAULTS)


class BaseAdapter(ABC):
    """Non-blocking link to a legged base. The plugin calls ``poll`` then ``send_velocity`` every control step."""

    @abstractmethod
    def poll(self, now: float) -> None:
        """Take in everything received since the last call (and send a heartbeat when one is due)."""

    @abstractmethod
    def send_velocity(self, vx: float, vy: float, wz: float, now: float, estop: bool = False) -> None:
        """Send a body-frame velocity command (already clamped by the safety layer)."""

    @abstractmethod
    def odometry(self) -> Odometry | None:
        """The latest odometry, or None before the first."""

    def status(self) -> BaseStatus | None:
        """The latest base status, or None when the transport has none."""
        return None

    @abstractmethod
    def link_alive(self, now: float) -> bool:
        """True while the base's heartbeat (or odometry, where there is no heartbeat) is fresh."""

    def scan(self):
        """The robot's latest LaserScan when the transport carries its lidar (ROS 2), else None."""
        return None

    def take_detections(self) -> list:
        """Camera detections received since the last call, when the transport carries them."""
        return []

    def counters(self) -> dict[str, int]:
        """Diagnostics: frames received and malformed ones by kind."""
        return {}

    def close(self) -> None:
        """Release the bus or node."""
