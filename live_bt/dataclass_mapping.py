"""Parameter dataclasses from YAML mappings: unknown keys are refused by name, nothing is silently ignored.

One check for every ``from_dict`` that builds a config dataclass from a mapping (the robot model, the A1's
carrot planner, safety limits and adapters). The caller picks the exception type (KeyError, ValueError)
and says what the parameters are of (``what``); range checks stay in the dataclasses' ``__post_init__``.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import MISSING, fields
from typing import Any, TypeVar

from .errors import ParameterError, UnknownParameterError

T = TypeVar("T")


def check_fields(cls: type, data: Mapping[str, Any], what: str, error: type[Exception] = KeyError) -> None:
    """Raise ``error`` naming the keys of ``data`` that are not fields of the dataclass ``cls`` (and the valid ones).

    For the ParameterError family the error is the structured UnknownParameterError (names kept as data).
    """
    names = {f.name for f in fields(cls)}
    unknown = sorted(set(data) - names)
    if unknown and issubclass(error, ParameterError):
        raise UnknownParameterError(unknown, names, what)
    if unknown:
        raise error(f"unknown {what} parameter(s) {unknown}; valid: {sorted(names)}")


def dataclass_from_mapping(cls: type[T], data: Mapping[str, Any] | None, what: str, *,
                           error: type[Exception] = KeyError, defaults: Mapping[str, Any] | None = None,
                           extra: Mapping[str, Any] | None = None) -> T:
    """``cls(**{**defaults, **data, **extra})`` once ``data`` has been checked.

    ``data`` must be None (no keys) or a mapping whose keys are fields of ``cls``, and every field without a
    default must be given (by ``data``, ``defaults`` or ``extra``); otherwise ``error`` names ``what`` and
    the keys. ``defaults`` sit under ``data`` and ``extra`` over it; neither is checked (the caller's own).
    """
    if data is None:
        data = {}
    if not isinstance(data, Mapping):
        raise error(f"{what} must be a mapping, got {type(data).__name__}")
    check_fields(cls, data, what, error)
    kwargs = {**(defaults or {}), **data, **(extra or {})}
    missing = [f.name for f in fields(cls) if f.default is MISSING and f.default_factory is MISSING
               and f.name not in kwargs]
    if missing:
        raise error(f"{what} needs {missing}")
    return cls(**kwargs)
