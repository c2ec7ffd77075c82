"""Typed parameter specs, checked against YAML values with their locations; also their JSON Schema.

One ``Param`` describes a key of a mission section or of a behavior-tree node: its type, default,
allowed choices and a one-line doc. The same specs drive validation, the node reference in
docs/missions.md and ``live-bt schema``, so the three cannot drift apart.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

from ..errors import SourceLocation
from ..located import YList, YMap, location_of
from .problems import Problems, suggest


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


def _type_name(value: Any) -> str:
    if isinstance(value, bool):
        return "a boolean"
    if isinstance(value, int):
        return "an integer"
    if isinstance(value, float):
        return "a number"
    if isinstance(value, str):
        return "a string"
    if value is None:
        return "null"
    if isinstance(value, dict):
        return "a mapping"
    if isinstance(value, list):
        return "a list"
    return type(value).__name__


def check_value(param: Param, value: Any, loc: SourceLocation, key: str, problems: Problems) -> Any:
    """The value converted to the param's type, or None after adding a problem."""
    t = param.type
    if t == "any":
        return value
    if t == "float":
        if isinstance(value, bool) or not isinstance(value, int | float) or not math.isfinite(value):
            problems.add(f"expected a number, got {_type_name(value)} ({value!r})", loc, key)
            return None
        value = float(value)
    elif t == "int":
        if isinstance(value, bool) or not isinstance(value, int):
            problems.add(f"expected an integer, got {_type_name(value)} ({value!r})", loc, key)
            return None
    elif t == "bool":
        if not isinstance(value, bool):
            problems.add(f"expected true or false, got {_type_name(value)} ({value!r})", loc, key)
            return None
    elif t in ("str", "choice"):
        if not isinstance(value, str):
            problems.add(f"expected a string, got {_type_name(value)} ({value!r})", loc, key)
            return None
        if t == "choice" and value not in param.choices:
            problems.add(f"'{value}' is not one of {', '.join(param.choices)}.{suggest(value, param.choices)}",
                         loc, key)
            return None
    elif t == "pose":
        ok = (isinstance(value, list) and len(value) in (2, 3)
              and all(isinstance(v, int | float) and not isinstance(v, bool) for v in value))
        if not ok:
            problems.add(f"expected a pose [x, y] or [x, y, yaw], got {value!r}", loc, key)
            return None
        value = [float(v) for v in value]
    elif t == "str_list":
        if not isinstance(value, list) or not all(isinstance(v, str) for v in value):
            problems.add(f"expected a list of strings, got {value!r}", loc, key)
            return None
        value = list(value)
    elif t == "mapping":
        if value is None:
            return {}
        if not isinstance(value, dict):
            problems.add(f"expected a mapping, got {_type_name(value)}", loc, key)
            return None
    if param.minimum is not None and isinstance(value, int | float) and value < param.minimum:
        problems.add(f"must be >= {param.minimum}, got {value}", loc, key)
        return None
    return value


def check_mapping(data: Any, spec: dict[str, Param], where: str, loc: SourceLocation, problems: Problems,
                  prefix: str = "") -> dict[str, Any]:
    """Validate a YAML mapping against ``spec``: unknown keys (with a hint), missing required keys, types.

    Returns the values with defaults filled in (keys whose value was bad are left out).
    """
    out: dict[str, Any] = {}
    if data is None:
        data = {}
    if not isinstance(data, dict):
        problems.add(f"{where} must be a mapping, got {_type_name(data)}", loc, prefix.rstrip(".") or None)
        return out
    for key, value in data.items():
        kloc = data.key_loc.get(key, loc) if isinstance(data, YMap) else loc
        if key not in spec:
            problems.add(f"unknown parameter of {where}.{suggest(str(key), spec)}", kloc, f"{prefix}{key}")
            continue
        checked = check_value(spec[key], value, location_of(data, key, loc), f"{prefix}{key}", problems)
        if checked is not None or value is None and spec[key].type == "any":
            out[key] = checked
    for key, param in spec.items():
        if key in data:
            continue
        if param.required:
            problems.add(f"missing required parameter of {where}", loc, f"{prefix}{key}")
        else:
            out[key] = param.default
    return out


def param_schema(param: Param) -> dict[str, Any]:
    """JSON Schema (draft 2020-12) of one parameter."""
    t = param.type
    if t == "float":
        s: dict[str, Any] = {"type": "number"}
    elif t == "int":
        s = {"type": "integer"}
    elif t == "bool":
        s = {"type": "boolean"}
    elif t == "str":
        s = {"type": "string"}
    elif t == "choice":
        s = {"type": "string", "enum": list(param.choices)}
    elif t == "pose":
        s = {"type": "array", "items": {"type": "number"}, "minItems": 2, "maxItems": 3}
    elif t == "str_list":
        s = {"type": "array", "items": {"type": "string"}}
    elif t == "mapping":
        s = {"type": "object"}
    else:
        s = {}
    if param.minimum is not None:
        s["minimum"] = param.minimum
    if param.doc:
        s["description"] = param.doc
    if not param.required and param.default is not None and not isinstance(param.default, dict | list):
        s["default"] = param.default
    return s


def mapping_schema(spec: dict[str, Param], doc: str = "") -> dict[str, Any]:
    s: dict[str, Any] = {"type": "object", "additionalProperties": False,
                         "properties": {k: param_schema(p) for k, p in spec.items()}}
    req = [k for k, p in spec.items() if p.required]
    if req:
        s["required"] = req
    if doc:
        s["description"] = doc
    return s


__all__ = ["Param", "REQUIRED", "check_value", "check_mapping", "param_schema", "mapping_schema", "YList"]
