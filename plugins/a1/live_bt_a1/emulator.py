"""An emulated A1 base on the far side of a python-can bus, for tests and demos without the robot.

It speaks a1_base.dbc: integrates the commanded body velocities into its odometry, reports odometry,
status and a heartbeat at their rates, stops when the host heartbeat or commands go missing (watchdog),
and can be told to fall, fault, go silent, be blocked (walking into a wall) or emit raw frames.
"""

from __future__ import annotations

import argparse
import math
import threading
import time
from dataclasses import dataclass

import can

from live_bt.clock import Clock, WallClock
from live_bt.geometry import wrap_angle

from .can_codec import ALL_FAULTS, DBC_PATH, FAULT_FELL, FAULT_WATCHDOG, TERMINAL_FAULTS, FrameCodec, open_bus
from .config import from_mapping, positive


@dataclass
class EmulatorConfig:
    """Rates (Hz) of what the base sends, and the watchdog and command timeouts (s)."""

    odom_rate: float = 50.0
    status_rate: float = 10.0
    heartbeat_rate: float = 20.0
    watchdog_timeout: float = 0.5     # no host heartbeat for this long -> stop, WATCHDOG fault bit
    command_timeout: float = 0.5      # no velocity command for this long -> stop
    step: float = 0.01                # s, integration sub-step
    battery: float = 95.0

    def __post_init__(self):
        for key in ("odom_rate", "status_rate", "heartbeat_rate", "watchdog_timeout", "command_timeout", "step"):
            positive("emulator", key, getattr(self, key))

    @classmethod
    def from_dict(cls, data) -> EmulatorConfig:
        return from_mapping(cls, data, "emulator")


class A1BaseEmulator:
    """The base side of the A1 CAN link. Drive it with ``step(now)``, or ``attach(clock)`` to follow a clock."""

    def __init__(self, interface: str = "virtual", channel: str | int = "a1", config: EmulatorConfig | None = None,
                 bus: can.BusABC | None = None, **bus_options):
        self.config = config or EmulatorConfig()
        self.codec = FrameCodec(DBC_PATH)
        self.bus = bus if bus is not None else open_bus(interface, channel, **bus_options)
        self.x = self.y = self.yaw = 0.0            # odometry frame = where the base powered up
        self.vx = self.vy = self.wz = 0.0           # velocity being executed
        self.cmd = (0.0, 0.0, 0.0)
        self.mode = "IDLE"
        self.faults = 0
        self.distance = 0.0
        self.commands_received = 0
        self.estopped = False
        self.blocked = False                        # walking in place against an obstacle
        self.silent_heartbeat = False
        self.silent_odometry = False
        self._t: float | None = None
        self._last_cmd: float | None = None
        self._last_host_hb: float | None = None
        self._host_counter = 0             # echoed in the base heartbeat: the host detects replays with it
        self._next = {"odom": -math.inf, "status": -math.inf, "heartbeat": -math.inf}
        self._seq = 0
        self._hb = 0
        self._lock = threading.Lock()
        self._thread: threading.Thread | None = None
        self._stop = threading.Event()
        self._attached = False

    # --- fault injection ----------------------------------------------------------------------------
    def inject_fall(self) -> None:
        """The base falls: it stops and reports mode FALLEN with the FELL fault bit."""
        with self._lock:
            self.mode, self.faults = "FALLEN", self.faults | FAULT_FELL
            self.vx = self.vy = self.wz = 0.0

    def inject_fault(self, bits: int) -> None:
        """Set fault bits (see can_codec FAULT_*); terminal ones put the base in mode FAULT."""
        if int(bits) & ~ALL_FAULTS:
            raise ValueError(f"unknown A1 fault bits {int(bits) & ~ALL_FAULTS:#x}; known: {ALL_FAULTS:#x}")
        with self._lock:
            self.faults |= int(bits)
            if self.faults & TERMINAL_FAULTS and self.mode != "FALLEN":
                self.mode = "FAULT"
                self.vx = self.vy = self.wz = 0.0

    def send_raw(self, arbitration_id: int, data: bytes, is_extended_id: bool = False) -> None:
        """Put an arbitrary frame on the bus (malformed-frame tests)."""
        self.bus.send(can.Message(arbitration_id=arbitration_id, data=data, is_extended_id=is_extended_id))

    # --- stepping -----------------------------------------------------------------------------------
    def attach(self, clock: Clock) -> A1BaseEmulator:
        """Step on every advance of a SimClock, or in a background thread on a wall clock."""
        if self._attached:
            raise RuntimeError("emulator already attached to a clock")
        self._attached = True
        if hasattr(clock, "on_advance"):
            clock.on_advance(lambda now, dt: self.step(now) if not self._stop.is_set() else None)
        else:
            def run():
                while not self._stop.wait(self.config.step):
                    self.step(clock.now())
            self._thread = threading.Thread(target=run, name="a1-base-emulator", daemon=True)
            self._thread.start()
        return self

    def step(self, now: float) -> None:
        """Read the host's frames, integrate motion up to ``now``, send what is due."""
        with self._lock:
            self._receive(now)
            self._integrate(now)
            self._publish(now)

    def _receive(self, now: float) -> None:
        while True:
            msg = self.bus.recv(timeout=0.0)
            if msg is None:
                return
            decoded = self.codec.decode(msg)
            if decoded is None:
                continue
            name, v = decoded
            if name == "A1_HostHeartbeat":
                self._last_host_hb = now
                self._host_counter = int(v["counter"])
            elif name == "A1_VelocityCmd":
                self.commands_received += 1
                self._last_cmd = now
                self.estopped = bool(v["estop"])
                self.cmd = (0.0, 0.0, 0.0) if self.estopped else (v["vx"], v["vy"], v["wz"])

    def _watchdog_ok(self, now: float) -> bool:
        c = self.config
        hb_ok = self._last_host_hb is not None and now - self._last_host_hb <= c.watchdog_timeout
        if hb_ok:
            self.faults &= ~FAULT_WATCHDOG
        elif self._last_host_hb is not None:
            self.faults |= FAULT_WATCHDOG
        cmd_ok = self._last_cmd is not None and now - self._last_cmd <= c.command_timeout
        return hb_ok and cmd_ok

    def _integrate(self, now: float) -> None:
        if self._t is None:
            self._t = now
            return
        dt_total = now - self._t
        self._t = now
        ok = self._watchdog_ok(now)
        if self.mode in ("FALLEN", "FAULT"):
            self.vx = self.vy = self.wz = 0.0
            return
        self.vx, self.vy, self.wz = self.cmd if ok and not self.estopped else (0.0, 0.0, 0.0)
        moving = self.vx or self.vy or self.wz
        self.mode = "ESTOP" if self.estopped else ("WALKING" if moving else "IDLE")
        if not moving or self.blocked or dt_total <= 0:
            return
        n = max(1, math.ceil(dt_total / self.config.step - 1e-9))
        h = dt_total / n
        for _ in range(n):
            mid = self.yaw + 0.5 * self.wz * h   # midpoint rule: exact enough for arcs at 10 ms
            c, s = math.cos(mid), math.sin(mid)
            dx, dy = (c * self.vx - s * self.vy) * h, (s * self.vx + c * self.vy) * h
            self.x += dx
            self.y += dy
            self.distance += math.hypot(dx, dy)
            self.yaw = wrap_angle(self.yaw + self.wz * h)

    def _due(self, key: str, rate: float, now: float) -> bool:
        if now + 1e-12 < self._next[key]:
            return False
        self._next[key] = max(self._next[key] + 1.0 / rate, now) if math.isfinite(self._next[key]) else now + 1 / rate
        return True

    def _publish(self, now: float) -> None:
        c = self.config
        out = []
        if not self.silent_odometry and self._due("odom", c.odom_rate, now):
            out.append(self.codec.encode("A1_OdomPose", {"x": self.x, "y": self.y, "yaw": self.yaw}, clamp=True))
            out.append(self.codec.encode("A1_OdomTwist", {"vx": self.vx, "vy": self.vy, "wz": self.wz,
                                                          "seq": self._seq}, clamp=True))
            self._seq = (self._seq + 1) % 256
        if self._due("status", c.status_rate, now):
            out.append(self.codec.encode("A1_Status", {"mode": self.codec.mode_value(self.mode),
                                                       "faults": self.faults, "battery": c.battery}, clamp=True))
        if not self.silent_heartbeat and self._due("heartbeat", c.heartbeat_rate, now):
            out.append(self.codec.encode("A1_BaseHeartbeat", {"counter": self._hb, "echo": self._host_counter},
                                         clamp=True))
            self._hb = (self._hb + 1) % 256
        for msg in out:
            try:
                self.bus.send(msg, timeout=0.0)
            except can.CanError:
                pass

    def close(self) -> None:
        self._stop.set()
        if self._thread is not None:
            self._thread.join(timeout=2.0)
        try:
            self.bus.shutdown()
        except Exception:  # already shut down
            pass


def main(argv: list[str] | None = None) -> int:
    """``python -m live_bt_a1.emulator --interface socketcan --channel vcan0``: an emulated base for demos."""
    ap = argparse.ArgumentParser(prog="python -m live_bt_a1.emulator", description=main.__doc__)
    ap.add_argument("--interface", default="virtual", help="python-can interface (socketcan, udp_multicast, ...)")
    ap.add_argument("--channel", default="a1", help="python-can channel (vcan0, can0, a multicast group, ...)")
    ap.add_argument("--duration", type=float, default=None, help="seconds to run (default: until interrupted)")
    args = ap.parse_args(argv)
    emu = A1BaseEmulator(args.interface, args.channel)
    clock = WallClock()
    emu.attach(clock)
    t0 = time.monotonic()
    try:
        while args.duration is None or time.monotonic() - t0 < args.duration:
            time.sleep(0.05)
    except KeyboardInterrupt:
        pass
    finally:
        emu.close()
    print(f"a1 emulator: {emu.commands_received} commands, walked {emu.distance:.2f} m, mode {emu.mode}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
