"""Building the A1 plugin's config dataclasses from YAML mappings: unknown keys and wrong types are refused."""

from __future__ import annotations

import math
from dataclasses import MISSING, fields
from typing import Any, TypeVar

T = TypeVar("T")


def from_mapping(cls: type[T], data: dict[str, Any] | None, where: str) -> T:
    """``cls(**data)`` after checking the keys; ValueError names ``where`` and the offending key."""
    if data is None:
        data = {}
    if not isinstance(data, dict):
        raise ValueError(f"A1 '{where}' must be a mapping, got {type(data).__name__}")
    names = {f.name for f in fields(cls)}
    unknown = sorted(set(data) - names)
    if unknown:
        raise ValueError(f"unknown A1 '{where}' parameter(s) {unknown}; valid: {sorted(names)}")
    missing = [f.name for f in fields(cls) if f.default is MISSING and f.default_factory is MISSING
               and f.name not in data]
    if missing:
        raise ValueError(f"A1 '{where}' needs {missing}")
    return cls(**data)


def positive(where: str, key: str, value: Any, ceiling: float | None = None) -> float:
    """A finite number > 0 (and <= ceiling), else ValueError naming the key."""
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value) or value <= 0:
        raise ValueError(f"A1 '{where}.{key}' must be a finite number > 0, got {value!r}")
    if ceiling is not None and value > ceiling:
        raise ValueError(f"A1 '{where}.{key}' = {value} exceeds the safety ceiling {ceiling}; refusing it")
    return float(value)
