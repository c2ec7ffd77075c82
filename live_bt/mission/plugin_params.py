"""A robot plugin's refusal of its ``params`` reported where the mission gives them (file:line and key)."""

from __future__ import annotations

from collections.abc import Callable
from typing import TypeVar

from ..errors import InputError, ParameterError, SourceLocation, UnknownParameterError

T = TypeVar("T")


def refused(plugin: str, params_loc: SourceLocation, call: Callable[[], T]) -> T:
    """``call()``; a plugin's complaint about its params becomes a ParameterError at ``params_loc``, keyed
    ``params.KEY`` when the plugin names the key."""
    prefix = f"plugin '{plugin}' refused its parameters: "
    try:
        return call()
    except UnknownParameterError as exc:
        key = f"params.{exc.key}" if exc.key else "params"
        raise exc.located(params_loc, key, prefix) from None
    except InputError as exc:
        raise ParameterError(prefix + exc.message, params_loc,
                             f"params.{exc.key}" if exc.key else "params") from None
    except (KeyError, ValueError, TypeError) as exc:
        raise ParameterError(prefix + str(exc.args[0] if exc.args else exc), params_loc, "params") from None
