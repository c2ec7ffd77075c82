"""YAML values checked against their ``Param`` specs, every problem reported with its file:line:column and key."""

from __future__ import annotations

import math
from typing import Any

from ..errors import SourceLocation, brief
from ..fields import Param
from ..located import YMap, location_of
from .problems import Problems, suggest


def _type_name(value: Any) -> str:
    if isinstance(value, bool):
        return "a boolean"
    if isinstance(value, int):
        return "an integer"
    if isinstance(value, float):
        return "a number" if math.isfinite(value) else "a non-finite number"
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
    if t in ("float", "int") and isinstance(value, str) and value in param.choices:
        return value          # a number param that also takes a word (time_limit: auto)
    if t == "float":
        if isinstance(value, bool) or not isinstance(value, int | float) or not math.isfinite(value):
            words = "".join(f" or '{c}'" for c in param.choices)
            hint = suggest(value, param.choices) if isinstance(value, str) and param.choices else ""
            problems.add(f"expected a number{words}, got {_type_name(value)} ({brief(value)}).{hint}".rstrip("."), loc,
                         key)
            return None
        value = float(value)
    elif t == "int":
        if isinstance(value, bool) or not isinstance(value, int):
            problems.add(f"expected an integer, got {_type_name(value)} ({brief(value)})", loc, key)
            return None
    elif t == "bool":
        if not isinstance(value, bool):
            problems.add(f"expected true or false, got {_type_name(value)} ({brief(value)})", loc, key)
            return None
    elif t in ("str", "choice"):
        if not isinstance(value, str):
            problems.add(f"expected a string, got {_type_name(value)} ({brief(value)})", loc, key)
            return None
        if t == "choice" and value not in param.choices:
            problems.add(f"'{value}' is not one of {', '.join(param.choices)}.{suggest(value, param.choices)}",
                         loc, key)
            return None
    elif t == "pose":
        ok = (isinstance(value, list) and len(value) in (2, 3)
              and all(isinstance(v, int | float) and not isinstance(v, bool) for v in value))
        if not ok:
            problems.add(f"expected a pose [x, y] or [x, y, yaw], got {brief(value)}", loc, key)
            return None
        value = [float(v) for v in value]
    elif t == "str_list":
        if not isinstance(value, list) or not all(isinstance(v, str) for v in value):
            problems.add(f"expected a list of strings, got {brief(value)}", loc, key)
            return None
        value = list(value)
    elif t == "mapping":
        if value is None:
            return {}
        if not isinstance(value, dict):
            problems.add(f"expected a mapping, got {_type_name(value)}", loc, key)
            return None
    if isinstance(value, int | float) and not isinstance(value, bool):
        low = param.minimum
        if low is not None and (value <= low if param.positive else value < low):
            problems.add(f"must be {'>' if param.positive else '>='} {low:g}, got {value:g}", loc, key)
            return None
        if param.maximum is not None and value > param.maximum:
            problems.add(f"must be <= {param.maximum:g}, got {value:g}", loc, key)
            return None
    return value


def check_mapping(data: Any, spec: dict[str, Param], where: str, loc: SourceLocation, problems: Problems,
                  prefix: str = "", required: bool = True) -> dict[str, Any]:
    """Validate a YAML mapping against ``spec``: unknown keys (with a hint), missing required keys (unless not
    ``required``: part of the mapping is in a file that could not be read), types.

    Returns the values with defaults filled in (keys whose value was bad or missing are left out).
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
            if required:
                problems.add(f"missing required parameter of {where}", loc, f"{prefix}{key}")
        else:
            out[key] = param.default
    return out
