"""The A1 base over CAN (python-can bus, frames per a1_base.dbc): velocity and heartbeat out; odometry,
status and the base's heartbeat in. Interface and channel come from config (socketcan, pcan, virtual, ...).

Link safety: the base's heartbeat counts only when its own counter moved and it echoes a host heartbeat
counter sent within ``heartbeat_timeout`` (a replayed or frozen frame does not keep a silent base alive);
frames of ids the base does not send are filtered below python-can where the interface can (kernel or
hardware filters), and are dropped before decoding otherwise, outside the budget of known frames, so a
flood cannot starve odometry.
"""

from __future__ import annotations

import math
from collections import deque
from dataclasses import dataclass, field
from typing import Any

import can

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
    max_frames_per_poll: int = 1000  # bound the work of one poll on a flooded bus (frames of the base's ids)
    max_dropped_per_poll: int = 20_000  # and of frames of other ids dropped undecoded (a 1 Mbit/s bus carries
    #                                    ~9000 frames/s, ~450 a 50 ms poll)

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


BASE_MESSAGES = ("A1_BaseHeartbeat", "A1_OdomPose", "A1_OdomTwist", "A1_Status")   # what the host reads
HOST_COUNTER_MODULO = 1 << 16    # the host heartbeat counter's range: it cycles every ~55 min at 20 Hz


def _filter_below(bus, ids: frozenset[int]) -> bool:
    """Give the bus acceptance filters for ``ids`` when the interface applies them below python-can (kernel
    or hardware); True if it does. Software filters are not set: with a zero timeout python-can's recv returns
    None for a filtered frame, which would end the drain early."""
    if type(bus)._apply_filters is can.BusABC._apply_filters:
        return False
    bus.set_filters([{"can_id": i, "can_mask": 0x7FF, "extended": False} for i in sorted(ids)])
    return True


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
        self._sent_heartbeats: deque[tuple[int, float]] = deque()   # (host counter, sent at), newest last
        self.stale_heartbeats = 0
        self.replayed_heartbeats = 0
        self.dropped_frames = 0
        self.overruns = 0
        self._next_heartbeat = -math.inf
        self._hb_counter = 0
        self._cmd_counter = 0
        self.send_errors = 0
        # the frame's own ranges (equal to the hardware ceilings): a last clamp so encoding never raises
        self._cmd_ranges = {s.name: float(s.maximum) for s in self.codec.message("A1_VelocityCmd").signals}
        self._base_ids = frozenset(self.codec.message(n).frame_id for n in BASE_MESSAGES)
        self.filtered_below = _filter_below(self.bus, self._base_ids)

    def poll(self, now: float) -> None:
        if now >= self._next_heartbeat:     # before draining: a base heartbeat already queued may echo this one
            self._send_heartbeat(now)
            self._next_heartbeat = now + self.config.heartbeat_period
        while self._sent_heartbeats and now - self._sent_heartbeats[0][1] > self.config.heartbeat_timeout:
            self._sent_heartbeats.popleft()
        known = dropped = 0
        limits = self.config
        while known < limits.max_frames_per_poll and dropped < limits.max_dropped_per_poll:
            msg = self.bus.recv(timeout=0.0)
            if msg is None:
                break
            if msg.arbitration_id not in self._base_ids or msg.is_extended_id:
                dropped += 1          # no decoding, not counted against the known frames: a flood cannot starve
                self.codec.malformed["unknown_id"] += 1
                continue
            known += 1
            decoded = self.codec.decode(msg)
            if decoded is not None:
                self._take(decoded[0], decoded[1], now)
        else:
            self.overruns += 1        # frames left queued: the next poll goes on with them
        self.dropped_frames += dropped

    def _send_heartbeat(self, now: float) -> None:
        self._send(self.codec.encode("A1_HostHeartbeat", {"counter": self._hb_counter}, clamp=True))
        self._sent_heartbeats.append((self._hb_counter, now))
        self._hb_counter = (self._hb_counter + 1) % HOST_COUNTER_MODULO

    def _take(self, name: str, v: dict[str, float], now: float) -> None:
        if name == "A1_OdomPose":
            self._odom = Odometry(v["x"], v["y"], v["yaw"], *self._twist, stamp=now)
        elif name == "A1_OdomTwist":
            self._twist = (v["vx"], v["vy"], v["wz"])
        elif name == "A1_Status":
            self._status = BaseStatus(self.codec.mode_name(int(v["mode"])), int(v["faults"]), float(v["battery"]),
                                      stamp=now)
        elif name == "A1_BaseHeartbeat":
            counter, echo = int(v["counter"]), int(v["echo"])
            if counter == self._last_base_counter:      # a repeated counter is a frozen or repeated frame
                self.stale_heartbeats += 1
            elif all(echo != c for c, _ in self._sent_heartbeats):   # echoes no recent host heartbeat: replayed
                self.replayed_heartbeats += 1
            else:
                self._last_base_heartbeat = now
                self._last_base_counter = counter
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
        out["replayed_heartbeats"] = self.replayed_heartbeats
        out["dropped_frames"] = self.dropped_frames
        out["overruns"] = self.overruns
        return out

    def close(self) -> None:
        try:
            self.bus.shutdown()
        except Exception:  # already shut down
            pass
