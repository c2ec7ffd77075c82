"""Collecting every validation problem of a mission, so they are reported together, with hints.

Each problem is an InputError naming file:line:column and the key; ``suggest`` adds the closest
valid name (difflib) so a typo reads "did you mean 'FollowCoverage'?".
"""

from __future__ import annotations

from collections.abc import Iterable
from difflib import get_close_matches

from ..errors import InputError, SourceLocation, ValidationFailed


def suggest(word: str, valid: Iterable[str]) -> str:
    """' Did you mean 'x'?' for the closest valid name, or a list of the valid names when none is close."""
    valid = sorted({str(v) for v in valid})
    close = get_close_matches(str(word), valid, n=1, cutoff=0.6)
    if close:
        return f" Did you mean '{close[0]}'?"
    if valid and len(valid) <= 12:
        return f" Valid: {', '.join(valid)}."
    return ""


class Problems:
    """An accumulator of InputErrors; ``raise_if_any`` raises them all at once."""

    def __init__(self) -> None:
        self.errors: list[InputError] = []

    def add(self, message: str, location: SourceLocation | None, key: str | None = None) -> None:
        self.errors.append(InputError(message, location, key))

    def extend(self, errors: Iterable[InputError]) -> None:
        self.errors.extend(errors)

    def __bool__(self) -> bool:
        return bool(self.errors)

    def raise_if_any(self) -> None:
        if self.errors:
            raise ValidationFailed(self.errors)
