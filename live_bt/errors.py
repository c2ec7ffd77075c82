"""Error types that carry a source location, so bad input is reported as file:line:column and key."""

from __future__ import annotations

from dataclasses import dataclass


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


class MapFormatError(InputError):
    """A map file that cannot be read (missing, truncated, non-numeric, wrong columns, bad image)."""


class PluginNotFoundError(LiveBtError):
    """A robot plugin name that no installed distribution registers."""
