"""Building the A1 plugin's config dataclasses from YAML mappings: unknown keys and wrong types are refused."""

from __future__ import annotations

import math
from typing import Any, TypeVar

from live_bt.dataclass_mapping import dataclass_from_mapping
from live_bt.errors import ParameterError, UnknownParameterError

T = TypeVar("T")


def from_mapping(cls: type[T], data: dict[str, Any] | None, where: str) -> T:
    """``cls(**data)`` after checking the keys (live_bt.dataclass_mapping); a ParameterError names ``where``.

    Unknown keys give UnknownParameterError keyed by the section (``can``, ``carrot``, ...; none for ``params``).
    """
    try:
        return dataclass_from_mapping(cls, data, f"A1 '{where}'", error=ParameterError)
    except UnknownParameterError as exc:
        raise exc.located(None, None if where == "params" else where) from None


def positive(where: str, key: str, value: Any, ceiling: float | None = None) -> float:
    """A finite number > 0 (and <= ceiling), else ValueError naming the key."""
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value) or value <= 0:
        raise ValueError(f"A1 '{where}.{key}' must be a finite number > 0, got {value!r}")
    if ceiling is not None and value > ceiling:
        raise ValueError(f"A1 '{where}.{key}' = {value} exceeds the safety ceiling {ceiling}; refusing it")
    return float(value)
