"""Typed reading of a located YAML tree: numbers, texts, poses and points, errors at file:line:column and key.

A Reader also collects: ``attempt`` and ``each`` record an item's problems and go on to the next item, so a
file reports all its problems in one pass."""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any, TypeVar

from ..errors import InputError, SourceLocation, ValidationFailed, brief
from ..geometry import Pose2D
from ..located import YList, YMap

T = TypeVar("T")


class Recorded(Exception):
    """An item's problems are already in ``Reader.errors``: the item is left out, the reading goes on."""


class Reader:
    """Typed access to the located YAML tree (live_bt.located) that raises InputError with file:line:column
    and a dotted key; ``loc`` arguments are where the value being read is written. ``errors`` holds the
    problems recorded by ``attempt`` and ``each``."""

    def __init__(self) -> None:
        self.errors: list[InputError] = []

    def err(self, message: str, loc: SourceLocation, key: str | None) -> InputError:
        return InputError(message, loc, key)

    def attempt(self, read: Callable[[], T], default: Any = None) -> T | Any:
        """``read()``, or ``default`` once its problems are recorded (one bad item does not hide the next)."""
        try:
            return read()
        except Recorded:
            pass
        except ValidationFailed as exc:
            self.errors.extend(exc.errors)
        except InputError as exc:
            self.errors.append(exc)
        return default

    def each(self, *reads: Callable[[], Any]) -> list[Any]:
        """Every read's value; when any fails, the problems of all are recorded and Recorded is raised."""
        before = len(self.errors)
        failed = object()
        values = [self.attempt(read, failed) for read in reads]
        if any(v is failed for v in values) or len(self.errors) != before:
            raise Recorded
        return values

    def raise_errors(self) -> None:
        """Raise the recorded problems (see ``raise_all``)."""
        raise_all(self.errors)

    def mapping(self, value: Any, loc: SourceLocation, key: str, allowed: tuple[str, ...] | None = None,
                required: tuple[str, ...] = ()) -> YMap:
        """``value`` if it is a mapping of allowed keys holding the required ones; else every unknown key (or,
        with none, every missing key) is raised at once."""
        if not isinstance(value, dict):
            raise self.err(f"expected a mapping, got {kind_of(value)}", loc, key)
        problems = [self.err(f"unknown key (allowed: {', '.join(allowed)})", value.loc_of(k), f"{key}.{k}")
                    for k in value if allowed is not None and k not in allowed]
        if not problems:   # a misspelt key is one problem, not also the required key it was meant to be
            problems = [self.err(f"missing required key '{k}'", value.loc, key) for k in required if k not in value]
        raise_all(problems)
        return value

    def seq(self, value: Any, loc: SourceLocation, key: str, min_len: int = 0) -> YList:
        if not isinstance(value, list):
            raise self.err(f"expected a list, got {kind_of(value)}", loc, key)
        if len(value) < min_len:
            raise self.err(f"expected at least {min_len} item(s), got {len(value)}", loc, key)
        return value

    def number(self, value: Any, loc: SourceLocation, key: str, positive: bool = False) -> float:
        if isinstance(value, bool) or not isinstance(value, int | float) or not math.isfinite(value):
            raise self.err(f"expected a number, got {brief(value)}", loc, key)
        if positive and value <= 0:
            raise self.err(f"must be positive, got {brief(value)}", loc, key)
        return float(value)

    def text(self, value: Any, loc: SourceLocation, key: str) -> str:
        if not isinstance(value, str) or not value.strip():
            raise self.err(f"expected a non-empty string, got {brief(value)}", loc, key)
        return value

    def field(self, m: YMap, k: str, key: str, kind: str, default: Any = ..., **kw) -> Any:
        """m[k] converted by ``kind`` ('number' | 'text'), or ``default`` when absent."""
        if k not in m:
            if default is ...:
                raise self.err(f"missing required key '{k}'", m.loc, key)
            return default
        return getattr(self, kind)(m[k], m.loc_of(k), f"{key}.{k}", **kw)

    def yaw(self, m: YMap, key: str) -> float:
        """Heading from ``yaw`` (radians) or ``yaw_deg`` (degrees); 0 when neither is given."""
        if "yaw" in m and "yaw_deg" in m:
            raise self.err("give either 'yaw' (radians) or 'yaw_deg' (degrees), not both", m.loc_of("yaw"), key)
        if "yaw_deg" in m:
            return math.radians(self.field(m, "yaw_deg", key, "number"))
        return self.field(m, "yaw", key, "number", 0.0)

    def pose(self, value: Any, loc: SourceLocation, key: str) -> Pose2D:
        m = self.mapping(value, loc, key, allowed=("x", "y", "yaw", "yaw_deg"), required=("x", "y"))
        return Pose2D(*self.each(lambda: self.field(m, "x", key, "number"), lambda: self.field(m, "y", key, "number"),
                                 lambda: self.yaw(m, key)))

    def point(self, value: Any, loc: SourceLocation, key: str) -> tuple[float, float]:
        s = self.seq(value, loc, key)
        if len(s) != 2:
            raise self.err(f"expected a point [x, y], got {len(s)} value(s)", loc, key)
        x, y = self.each(lambda: self.number(s[0], s.loc_of(0), key), lambda: self.number(s[1], s.loc_of(1), key))
        return (x, y)


def raise_all(errors: list[InputError]) -> None:
    """Raise the problems: one as it is, several as a ValidationFailed; nothing when there are none."""
    if len(errors) == 1:
        raise errors[0]
    if errors:
        raise ValidationFailed(errors)


def kind_of(value: Any) -> str:
    if isinstance(value, dict):
        return "a mapping"
    if isinstance(value, list):
        return "a list"
    return f"{type(value).__name__} {brief(value)}"
