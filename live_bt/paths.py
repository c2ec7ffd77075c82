"""How files are named in messages, and which folders an input file may name (shared by every reader)."""

from __future__ import annotations

import os
from collections.abc import Iterable, Sequence
from pathlib import Path

from .errors import InputError, SourceLocation


def display_path(path: Path) -> str:
    """``path`` relative to the working directory when that is shorter, else as given."""
    try:
        rel = os.path.relpath(path)
    except ValueError:
        return str(path)
    return rel if not rel.startswith("..") else str(path)


def inside(path: Path, roots: Iterable[Path]) -> bool:
    """True when ``path`` (resolved, symlinks followed) lies in one of the folder trees ``roots``."""
    real = path.resolve()
    return any(real.is_relative_to(root.resolve()) for root in roots)


def confined(path: Path, roots: Sequence[Path], location: SourceLocation, key: str) -> Path:
    """``path`` resolved, when it lies in one of ``roots``; else an InputError at ``location`` naming ``key``.

    A mission may name files (include, tree, world) only in its own folder tree and the installed missions,
    so a shared mission file cannot make live_bt read anything else; ``--allow-root DIR`` adds a root."""
    real = path.resolve()
    if not inside(real, roots):
        allowed = ", ".join(display_path(r) for r in roots)
        raise InputError(f"{display_path(real)} is outside the folders a mission may read ({allowed}); "
                         "allow its folder with --allow-root DIR", location, key)
    return real
