"""The A1 base's CAN frame layout (a1_base.dbc) encoded and decoded with cantools, defensively.

A frame that does not match the DBC (unknown id, wrong length, a value outside its signal's range,
a mode that has no name) is counted by kind and ignored: a noisy bus must never crash the robot.
"""

from __future__ import annotations

import math
from collections import Counter
from pathlib import Path
from typing import Any

import can
import cantools

DBC_PATH = Path(__file__).with_name("a1_base.dbc")

# Fault bits of A1_Status.faults (see the DBC comment).
FAULT_FELL = 1 << 0
FAULT_MOTOR_OVERTEMP = 1 << 1
FAULT_JOINT = 1 << 2
FAULT_LOW_BATTERY = 1 << 3
FAULT_WATCHDOG = 1 << 4
ALL_FAULTS = FAULT_FELL | FAULT_MOTOR_OVERTEMP | FAULT_JOINT | FAULT_LOW_BATTERY | FAULT_WATCHDOG
# Faults after which the base cannot walk on: the handle fails with reason fell.
TERMINAL_FAULTS = FAULT_FELL | FAULT_MOTOR_OVERTEMP | FAULT_JOINT

MALFORMED_KINDS = ("unknown_id", "wrong_length", "out_of_range", "bad_frame")


class FrameCodec:
    """Encode named messages to ``can.Message`` and decode received frames, counting malformed ones."""

    def __init__(self, dbc_path: str | Path = DBC_PATH):
        self.db = cantools.database.load_file(str(dbc_path))
        self._by_id = {m.frame_id: m for m in self.db.messages}
        # per frame id: (signal, lowest, highest accepted value (half a step of slack), named values or None)
        self._checks = {m.frame_id: [(sg.name, (-math.inf if sg.minimum is None else sg.minimum - 0.5 * abs(sg.scale)),
                                      (math.inf if sg.maximum is None else sg.maximum + 0.5 * abs(sg.scale)),
                                      (set(int(k) for k in sg.choices) if sg.choices else None))
                                     for sg in m.signals] for m in self.db.messages}
        self._ranges = {m.name: {s.name: (s.minimum, s.maximum) for s in m.signals} for m in self.db.messages}
        self.malformed: Counter[str] = Counter({k: 0 for k in MALFORMED_KINDS})
        self.received: Counter[str] = Counter()

    def message(self, name: str):
        return self.db.get_message_by_name(name)

    def encode(self, name: str, signals: dict[str, Any], clamp: bool = False) -> can.Message:
        """A frame for message ``name``. Values outside the DBC ranges raise (cantools strict encoding), or
        with ``clamp`` are saturated to the range first (and encoded without the slower strict check)."""
        m = self.db.get_message_by_name(name)
        if clamp:
            ranges = self._ranges[name]
            signals = {k: min(max(v, ranges[k][0]), ranges[k][1]) for k, v in signals.items()}
            return can.Message(arbitration_id=m.frame_id, data=m.encode(signals, strict=False), is_extended_id=False)
        return can.Message(arbitration_id=m.frame_id, data=m.encode(signals), is_extended_id=False)

    def decode(self, msg: can.Message | None) -> tuple[str, dict[str, float]] | None:
        """(message name, signal values), or None for a malformed or irrelevant frame (counted)."""
        if msg is None:
            return None
        if msg.is_error_frame or msg.is_remote_frame:
            self.malformed["bad_frame"] += 1
            return None
        m = None if msg.is_extended_id else self._by_id.get(msg.arbitration_id)
        if m is None:
            self.malformed["unknown_id"] += 1
            return None
        if len(msg.data) != m.length:
            self.malformed["wrong_length"] += 1
            return None
        try:
            values = m.decode(bytes(msg.data), decode_choices=False)
        except Exception:  # cantools raises several types on garbage; any of them means "ignore the frame"
            self.malformed["bad_frame"] += 1
            return None
        for sig_name, lo, hi, choices in self._checks[m.frame_id]:
            v = values[sig_name]
            if v < lo or v > hi or (choices is not None and int(v) not in choices):
                self.malformed["out_of_range"] += 1
                return None
        self.received[m.name] += 1
        return m.name, values

    def mode_name(self, value: int) -> str:
        sig = self.db.get_message_by_name("A1_Status").get_signal_by_name("mode")
        return str(sig.choices[int(value)])

    def mode_value(self, name: str) -> int:
        sig = self.db.get_message_by_name("A1_Status").get_signal_by_name("mode")
        for k, v in sig.choices.items():
            if str(v) == name:
                return int(k)
        raise KeyError(f"unknown A1 mode {name!r}; valid: {[str(v) for v in sig.choices.values()]}")


def open_bus(interface: str, channel: str | int, **kwargs: Any) -> can.BusABC:
    """A python-can bus; says which interfaces exist when the name is wrong."""
    if interface not in can.VALID_INTERFACES:
        raise ValueError(f"A1 CAN 'interface' {interface!r} is not a python-can interface; valid: "
                         f"{sorted(can.VALID_INTERFACES)}")
    return can.Bus(interface=interface, channel=channel, **kwargs)
