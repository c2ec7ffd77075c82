"""Error types that carry a source location, so bad input is reported as file:line:column and key."""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass
from difflib import get_close_matches


@dataclass(frozen=True)
class SourceLocation:
    """Where in which file a problem is (1-based line and column; 0 when unknown)."""

    file: str
    line: int = 0
    column: int = 0

    def __str__(self) -> str:
        if self.line and self.column:
            return f"{self.file}:{self.line}:{self.column}"
        if self.line:
            return f"{self.file}:{self.line}"
        return self.file


class LiveBtError(Exception):
    """Base of every error live_bt reports to a user (the CLI prints these without a traceback)."""


class InputError(LiveBtError):
    """Bad input file: names the file, the line (and column) and, where it applies, the key."""

    def __init__(self, message: str, location: SourceLocation | str | None = None, key: str | None = None):
        if isinstance(location, str):
            location = SourceLocation(location)
        self.location = location
        self.key = key
        self.message = message
        prefix = f"{location}: " if location else ""
        keypart = f"'{key}': " if key else ""
        super().__init__(f"{prefix}{keypart}{message}")


class ValidationFailed(LiveBtError):
    """One or more problems found in a mission, world or YAML file; ``errors`` lists each InputError in file order,
    each once (a file read twice, e.g. included by two files, reports its problems once)."""

    def __init__(self, errors: list[InputError]):
        self.errors = sorted({str(e): e for e in errors}.values(), key=_order)
        n = len(self.errors)
        lines = [f"{n} problem{'s' if n != 1 else ''} found:"] + [f"  {e}" for e in self.errors]
        super().__init__("\n".join(lines))


def _order(err: InputError) -> tuple[str, int, int, str]:
    loc = err.location or SourceLocation("")
    return (loc.file, loc.line, loc.column, str(err))


def brief(value: object, limit: int = 60) -> str:
    """``repr(value)`` cut to its first line and ``limit`` characters: what a message may quote of the input."""
    text = repr(value)
    first = text.split("\\n", 1)[0].split("\n", 1)[0]
    if len(first) > limit:
        first = first[:limit]
    return first + ("..." if first != text else "")


class MapFormatError(InputError):
    """A map file that cannot be read (missing, truncated, non-numeric, wrong columns, bad image)."""


class ParameterError(InputError, ValueError):
    """A robot plugin refused its ``params`` (a bad value or type); ``key`` names the section when known. Also a
    ValueError: a plugin's own checks raise ValueError, so its callers catch both as one."""


class UnknownParameterError(ParameterError):
    """Parameter names nobody knows, with the valid ones: "did you mean" is computed from these names."""

    def __init__(self, unknown: Iterable[str], valid: Iterable[str], what: str = "",
                 location: SourceLocation | str | None = None, key: str | None = None, prefix: str = ""):
        self.unknown, self.valid, self.what, self.prefix = sorted(unknown), sorted(valid), what, prefix
        hint = self.hint()
        super().__init__(f"{prefix}unknown {what + ' ' if what else ''}parameter(s) {self.unknown}; "
                         f"valid: {self.valid}." + (f" {hint}" if hint else ""), location, key)

    def suggestions(self) -> dict[str, str]:
        """Each unknown name that resembles a valid one, with that one."""
        return {u: close[0] for u in self.unknown if (close := get_close_matches(u, self.valid, n=1))}

    def hint(self) -> str:
        pairs = ", ".join(f"'{u}' -> '{v}'" for u, v in self.suggestions().items())
        return f"Did you mean {pairs}?" if pairs else ""

    def located(self, location: SourceLocation | str | None, key: str | None,
                prefix: str = "") -> UnknownParameterError:
        """The same error reported at ``location`` and ``key`` (where the mission file gives the params)."""
        return UnknownParameterError(self.unknown, self.valid, self.what, location, key, prefix)


class PluginError(LiveBtError):
    """A robot plugin that cannot be used."""


class PluginNotFoundError(PluginError):
    """A robot plugin name that no installed distribution registers."""


class PluginContractError(PluginError):
    """An entry point that does not name a RobotPlugin subclass."""
