"""Parameter dataclasses from YAML mappings: unknown keys are refused by name, nothing is silently ignored.

One builder for every ``from_dict`` of a config dataclass (robot model, perception, team, plugins). The
caller picks the exception type: a plain one (KeyError, ValueError) gets the message, an InputError also
the location ``where`` and the offending key. Nested dataclasses, angles written in degrees, aliases
and per-value conversion are options; NaN is refused for every field, infinity unless the field's metadata
is INFINITE_OK; range checks stay in the dataclasses' ``__post_init__``.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterable, Mapping
from dataclasses import MISSING, Field, fields
from difflib import get_close_matches
from typing import Any, TypeVar

from .errors import InputError, ParameterError, SourceLocation, UnknownParameterError

T = TypeVar("T")

# alias key -> (field it sets, fn(alias value, the whole mapping) -> field value)
Aliases = Mapping[str, tuple[str, Callable[[Any, Mapping[str, Any]], Any]]]
# dataclass field metadata of a number that may be infinite (meaning "never"): field(default=..., metadata=INFINITE_OK)
INFINITE_OK: Mapping[str, Any] = {"infinite": True}
# fn(dotted key, value, the dataclass field) -> value; raises ValueError or TypeError naming the key
Convert = Callable[[str, Any, Field], Any]


def _error(error: type[Exception], message: str, where: SourceLocation | str | None, key: str | None) -> Exception:
    if issubclass(error, InputError):
        return error(message, where, key)
    return error(f"{where}: {message}" if where else message)


def check_fields(cls: type, data: Mapping[str, Any], what: str, error: type[Exception] = KeyError, *,
                 where: SourceLocation | str | None = None, prefix: str = "", also: Iterable[str] = ()) -> None:
    """Raise ``error`` naming the keys of ``data`` that are not fields of the dataclass ``cls`` (nor in ``also``).

    For the ParameterError family the error is the structured UnknownParameterError (names kept as data)."""
    names = {f.name for f in fields(cls)} | set(also)
    raw = sorted(set(data) - names, key=str)
    unknown = [prefix + k for k in raw]
    if unknown and issubclass(error, ParameterError):
        raise UnknownParameterError(raw, names, what, where, prefix.rstrip(".") or None)
    if unknown:
        close = {k: m[0] for k in raw if (m := get_close_matches(str(k), sorted(names), n=1))}
        hint = " Did you mean " + ", ".join(f"'{k}' -> '{v}'" for k, v in close.items()) + "?" if close else ""
        raise _error(error, f"unknown {what} parameter(s) {unknown}; valid: {sorted(names)}.{hint}", where,
                     unknown[0])


def dataclass_from_mapping(cls: type[T], data: Mapping[str, Any] | None, what: str, *,
                           error: type[Exception] = KeyError, where: SourceLocation | str | None = None,
                           defaults: Mapping[str, Any] | None = None, extra: Mapping[str, Any] | None = None,
                           nested: Mapping[str, type] | None = None, degrees: Iterable[str] = (),
                           aliases: Aliases | None = None, convert: Convert | None = None,
                           also_valid: Iterable[str] = (), prefix: str = "") -> T:
    """``cls(**{**defaults, **data, **extra})`` once ``data`` has been checked and converted.

    ``data`` must be None (no keys) or a mapping whose keys are fields of ``cls`` (or ``aliases``), and every
    field without a default must be given; otherwise ``error`` names ``what`` and the keys. Then, key by key:
    an alias is turned into its field (giving both is an error); a ``nested`` field's mapping is built into
    its dataclass the same way (keys named ``field.key``); a ``degrees`` field above 2 pi is read as degrees;
    ``convert`` maps the other values (a ValueError or TypeError it raises becomes ``error`` for InputError
    callers, else propagates). ``defaults`` sit under ``data`` and ``extra`` over it; neither is checked.
    ``also_valid``: keys the caller took out of the mapping itself (listed as valid in the error).
    With an InputError ``error``, an InputError without location from ``cls`` gets ``where``.
    """
    if data is None:
        data = {}
    if not isinstance(data, Mapping):
        raise _error(error, f"{what} {prefix.rstrip('.') + ' ' if prefix else ''}must be a mapping, "
                            f"got {type(data).__name__}", where, prefix.rstrip(".") or None)
    aliases = aliases or {}
    nested = nested or {}
    degrees = set(degrees)
    check_fields(cls, data, what, error, where=where, prefix=prefix, also=[*aliases, *also_valid])
    by_name = {f.name: f for f in fields(cls)}
    given: dict[str, Any] = {}
    for key, value in data.items():
        if key in aliases:
            target, fn = aliases[key]
            if target in data:
                raise _error(error, f"give either {prefix}{key} or {prefix}{target}, not both", where, prefix + key)
            given[target] = _converted(lambda v=value, fn=fn: fn(v, data), error, where, prefix + key)
        elif key in nested:
            given[key] = value if isinstance(value, nested[key]) else dataclass_from_mapping(
                nested[key], value, what, error=error, where=where, nested=None, degrees=degrees, convert=convert,
                prefix=f"{prefix}{key}.")
        elif key in degrees and isinstance(value, int | float) and value > 2 * math.pi + 1e-9:
            given[key] = math.radians(value)
        elif convert is not None:
            given[key] = _converted(lambda v=value, k=key: convert(prefix + k, v, by_name[k]), error, where,
                                    prefix + key)
        else:
            given[key] = value
    for key, value in given.items():     # NaN never; infinity only where the field says it means "never"
        if isinstance(value, float) and not math.isfinite(value) and not (
                math.isinf(value) and key in by_name and by_name[key].metadata.get("infinite")):
            raise _error(error, f"{prefix}{key} must be a finite number, got {value}", where, prefix + key)
    kwargs = {**(defaults or {}), **given, **(extra or {})}
    missing = [f.name for f in fields(cls) if f.default is MISSING and f.default_factory is MISSING
               and f.name not in kwargs]
    if missing:
        raise _error(error, f"{what} needs {[prefix + m for m in missing]}", where, prefix + missing[0])
    if not issubclass(error, InputError) or issubclass(error, ParameterError):
        return cls(**kwargs)     # a plugin's own ValueError / TypeError reaches its caller as it is
    try:
        return cls(**kwargs)
    except InputError as e:
        if e.location is not None or where is None:
            raise
        raise type(e)(e.message, where, e.key) from None
    except (TypeError, ValueError) as e:
        raise _error(error, f"bad value: {e}", where, None) from None


def _converted(fn: Callable[[], Any], error: type[Exception], where, key: str) -> Any:
    if not issubclass(error, InputError) or issubclass(error, ParameterError):
        return fn()
    try:
        return fn()
    except InputError as e:
        raise type(e)(e.message, e.location or where, e.key or key) from None
    except (TypeError, ValueError) as e:
        raise _error(error, str(e), where, key) from None
