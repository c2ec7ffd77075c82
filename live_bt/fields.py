"""Typed parameter specs (``Param``): a key of a mission section or a behavior-tree node's declared port.

The node library (live_bt.bt) declares its nodes' params with these and the mission format
(live_bt.mission) checks YAML against them and documents them, so both import this module and
neither imports the other for it.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any


class _Required:
    def __repr__(self) -> str:
        return "REQUIRED"


REQUIRED: Any = _Required()

TYPES = ("float", "int", "bool", "str", "choice", "pose", "str_list", "mapping", "any")

MAX_RATE = 100.0              # Hz: ticks, localization steps, sensor rates
MAX_TIME_LIMIT = 7 * 86400.0  # s of mission time a run may be given (a week)


@dataclass(frozen=True)
class Param:
    """One parameter: ``type`` in TYPES, ``default`` (REQUIRED when it must be given), ``doc``; a number's range
    is [``minimum``, ``maximum``] (``minimum`` excluded when ``positive``), so no input asks for unbounded work."""

    type: str
    default: Any = REQUIRED
    doc: str = ""
    choices: tuple = ()
    minimum: float | None = None
    maximum: float | None = None
    positive: bool = False

    def __post_init__(self) -> None:
        if self.type not in TYPES:
            raise ValueError(f"unknown param type {self.type!r}")

    @property
    def required(self) -> bool:
        return self.default is REQUIRED
