"""Typed reading of a located YAML tree: numbers, texts, poses and points, errors at file:line:column and key."""

from __future__ import annotations

import math
from typing import Any

from ..errors import InputError, SourceLocation, brief
from ..geometry import Pose2D
from ..located import YList, YMap


class Reader:
    """Typed access to the located YAML tree (live_bt.located) that raises InputError with file:line:column
    and a dotted key; ``loc`` arguments are where the value being read is written."""

    def err(self, message: str, loc: SourceLocation, key: str | None) -> InputError:
        return InputError(message, loc, key)

    def mapping(self, value: Any, loc: SourceLocation, key: str, allowed: tuple[str, ...] | None = None,
                required: tuple[str, ...] = ()) -> YMap:
        if not isinstance(value, dict):
            raise self.err(f"expected a mapping, got {kind_of(value)}", loc, key)
        for k in value:
            if allowed is not None and k not in allowed:
                raise self.err(f"unknown key (allowed: {', '.join(allowed)})", value.loc_of(k), f"{key}.{k}")
        for k in required:
            if k not in value:
                raise self.err(f"missing required key '{k}'", value.loc, key)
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
        return Pose2D(self.field(m, "x", key, "number"), self.field(m, "y", key, "number"), self.yaw(m, key))

    def point(self, value: Any, loc: SourceLocation, key: str) -> tuple[float, float]:
        s = self.seq(value, loc, key)
        if len(s) != 2:
            raise self.err(f"expected a point [x, y], got {len(s)} value(s)", loc, key)
        return (self.number(s[0], s.loc_of(0), key), self.number(s[1], s.loc_of(1), key))


def kind_of(value: Any) -> str:
    if isinstance(value, dict):
        return "a mapping"
    if isinstance(value, list):
        return "a list"
    return f"{type(value).__name__} {brief(value)}"
