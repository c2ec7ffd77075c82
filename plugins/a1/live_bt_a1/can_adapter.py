"""The A1 base over CAN (python-can bus, frames per a1_base.dbc): velocity and heartbeat out; odometry,
status and the base's heartbeat in. Interface and channel come from config (socketcan, pcan, virtual, ...).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

from .base_adapter import BaseAdapter, BaseStatus, Odometry
from .can_codec import DBC_PATH, FrameCodec, open_bus
from .config import from_mapping, positive


@dataclass
class CanConfig:
    """python-can ``interface`` and ``channel`` (plus ``bus_options`` passed to can.Bus), DBC file, timings."""

    interface: str = "virtual"
    channel: str | int | None = None   # required except on 'virtual' (default there: "a1")
    bitrate: int | None = None
    bus_options: dict[str, Any] = field(default_factory=dict)
    dbc: str | None = None
    heartbeat_period: float = 0.05   # s between host heartbeats
    heartbeat_timeout: float = 0.5   # s without a base heartbeat -> link lost (robot stopped)
    max_frames_per_poll: int = 1000  # bound the work of one poll on a flooded bus

    def __post_init__(self):
        positive("can", "heartbeat_period", self.heartbeat_period)
        positive("can", "heartbeat_timeout", self.heartbeat_timeout, ceiling=2.0)
        if not isinstance(self.interface, str):
            raise ValueError(f"A1 'can.interface' must be a string, got {self.interface!r}")
        if self.channel is None:
            if self.interface != "virtual":
                raise ValueError(f"A1 'can.channel' is required for interface {self.interface!r} (e.g. can0)")
            self.channel = "a1"
        if not isinstance(self.bus_options, dict):
            raise ValueError("A1 'can.bus_options' must be a mapping")
        if self.heartbeat_period >= self.heartbeat_timeout:
            raise ValueError("A1 'can.heartbeat_period' must be shorter than 'can.heartbeat_timeout'")

    @classmethod
    def from_dict(cls, data: dict[str, Any] | None) -> CanConfig:
        return from_mapping(cls, data, "can")

    def bus_kwargs(self) -> dict[str, Any]:
        kw = dict(self.bus_options)
        if self.bitrate is not None:
            kw["bitrate"] = self.bitrate
        return kw


class CanBaseAdapter(BaseAdapter):
    """Host side of the A1 CAN link. Never blocks: ``poll`` drains what is queued with a zero timeout."""

    def __init__(self, config: CanConfig | None = None, bus=None):
        self.config = config or CanConfig()
        self.codec = FrameCodec(self.config.dbc or DBC_PATH)
        self.bus = bus if bus is not None else open_bus(self.config.interface, self.config.channel,
                                                        **self.config.bus_kwargs())
        self._odom: Odometry | None = None
        self._pose: tuple[float, float, float] | None = None
        self._twist = (0.0, 0.0, 0.0)
        self._status: BaseStatus | None = None
        self._last_base_heartbeat: float | None = None
        self._last_base_counter: int | None = None
        self.stale_heartbeats = 0
        self._next_heartbeat = -math.inf
        self._hb_counter = 0
        self._cmd_counter = 0
        self.send_errors = 0
        # the frame's own ranges (equal to the hardware ceilings): a last clamp so encoding never raises
        self._cmd_ranges = {s.name: float(s.maximum) for s in self.codec.message("A1_VelocityCmd").signals}

    def poll(self, now: float) -> None:
        for _ in range(self.config.max_frames_per_poll):
            msg = self.bus.recv(timeout=0.0)
            if msg is None:
                break
            decoded = self.codec.decode(msg)
            if decoded is not None:
                self._take(decoded[0], decoded[1], now)
        if now >= self._next_heartbeat:
            self._send(self.codec.encode("A1_HostHeartbeat", {"counter": self._hb_counter}, clamp=True))
            self._hb_counter = (self._hb_counter + 1) % 256
            self._next_heartbeat = now + self.config.heartbeat_period

    def _take(self, name: str, v: dict[str, float], now: float) -> None:
        if name == "A1_OdomPose":
            self._odom = Odometry(v["x"], v["y"], v["yaw"], *self._twist, stamp=now)
        elif name == "A1_OdomTwist":
            self._twist = (v["vx"], v["vy"], v["wz"])
        elif name == "A1_Status":
            self._status = BaseStatus(self.codec.mode_name(int(v["mode"])), int(v["faults"]), float(v["battery"]),
                                      stamp=now)
        elif name == "A1_BaseHeartbeat":
            counter = int(v["counter"])
            if counter != self._last_base_counter:  # a repeated counter is a replayed or frozen frame
                self._last_base_heartbeat = now
                self._last_base_counter = counter
            else:
                self.stale_heartbeats += 1
        # our own frame types (a second host on the bus) are valid but not for us: ignore

    def send_velocity(self, vx: float, vy: float, wz: float, now: float, estop: bool = False) -> None:
        sig = self._cmd_ranges
        vx, vy, wz = (min(max(float(v), -lim), lim) if math.isfinite(v) else 0.0
                      for v, lim in ((vx, sig["vx"]), (vy, sig["vy"]), (wz, sig["wz"])))
        msg = self.codec.encode("A1_VelocityCmd", {"vx": vx, "vy": vy, "wz": wz, "counter": self._cmd_counter,
                                                   "estop": int(bool(estop))}, clamp=True)
        self._cmd_counter = (self._cmd_counter + 1) % 256
        self._send(msg)

    def _send(self, msg) -> None:
        try:
            self.bus.send(msg, timeout=0.0)
        except Exception:  # a full TX queue or a bus-off must not kill the control loop; counted
            self.send_errors += 1

    def odometry(self) -> Odometry | None:
        return self._odom

    def status(self) -> BaseStatus | None:
        return self._status

    def link_alive(self, now: float) -> bool:
        return self._last_base_heartbeat is not None and now - self._last_base_heartbeat <= \
            self.config.heartbeat_timeout

    def counters(self) -> dict[str, int]:
        out = {f"rx_{k}": v for k, v in self.codec.received.items()}
        out.update({f"malformed_{k}": v for k, v in self.codec.malformed.items()})
        out["malformed"] = sum(self.codec.malformed.values())
        out["send_errors"] = self.send_errors
        out["stale_heartbeats"] = self.stale_heartbeats
        return out

    def close(self) -> None:
        try:
            self.bus.shutdown()
        except Exception:  # already shut down
            pass
