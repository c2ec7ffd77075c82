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


@dataclass(frozen=True)
class Param:
    """One parameter: ``type`` in TYPES, ``default`` (REQUIRED when it must be given), ``doc``."""

    type: str
    default: Any = REQUIRED
    doc: str = ""
    choices: tuple = ()
    minimum: float | None = None

    def __post_init__(self) -> None:
        if self.type not in TYPES:
            raise ValueError(f"unknown param type {self.type!r}")

    @property
    def required(self) -> bool:
        return self.default is REQUIRED
