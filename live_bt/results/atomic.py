"""Atomic file output: write to a temporary file, fsync, rename; a run directory is complete only when marked.

A reader (the bench resuming, a user) must never mistake a half-written file or run for a finished one:
every file appears whole or not at all, and ``COMPLETE`` is written last.
"""

from __future__ import annotations

import contextlib
import json
import os
import tempfile
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import numpy as np

COMPLETE_MARK = "COMPLETE"


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


def _fsync_dir(path: Path) -> None:
    try:
        fd = os.open(path, os.O_RDONLY)
    except OSError:
        return
    try:
        os.fsync(fd)
    except OSError:
        pass
    finally:
        os.close(fd)


@contextlib.contextmanager
def atomic_path(path: str | os.PathLike) -> Iterator[Path]:
    """Yield a temporary path beside ``path``; on success it is fsynced and renamed onto ``path``.

    For writers that want a file name (matplotlib, a bag writer). On an exception the temporary is
    removed and ``path`` is left untouched.
    """
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    os.fchmod(fd, 0o666 & ~_umask())  # mkstemp makes 0600; give the file the usual permissions
    os.close(fd)
    tmp_path = Path(tmp)
    try:
        yield tmp_path
        with open(tmp_path, "rb+") as fh:
            fh.flush()
            os.fsync(fh.fileno())
        os.replace(tmp_path, path)
        _fsync_dir(path.parent)
    except BaseException:
        with contextlib.suppress(FileNotFoundError):
            tmp_path.unlink()
        raise


def write_bytes(path: str | os.PathLike, data: bytes) -> Path:
    """Write ``data`` to ``path`` atomically."""
    with atomic_path(path) as tmp:
        tmp.write_bytes(data)
    return Path(path)


def write_text(path: str | os.PathLike, text: str) -> Path:
    """Write ``text`` (UTF-8) to ``path`` atomically."""
    return write_bytes(path, text.encode("utf-8"))


def write_json(path: str | os.PathLike, obj: Any) -> Path:
    """Write ``obj`` as indented JSON to ``path`` atomically."""
    return write_text(path, json.dumps(obj, indent=2, sort_keys=False, default=_json_default) + "\n")


def _json_default(obj: Any) -> Any:
    if isinstance(obj, np.generic):
        return obj.item()
    if isinstance(obj, np.ndarray):
        return obj.tolist()
    if hasattr(obj, "as_tuple"):
        return list(obj.as_tuple())
    raise TypeError(f"not JSON serialisable: {type(obj).__name__}")


def mark_complete(run_dir: str | os.PathLike) -> Path:
    """Mark ``run_dir`` complete (the last file a run writes)."""
    return write_text(Path(run_dir) / COMPLETE_MARK, "complete\n")


def is_complete(run_dir: str | os.PathLike) -> bool:
    """True when ``run_dir`` was marked complete by ``mark_complete``."""
    return (Path(run_dir) / COMPLETE_MARK).is_file()


def clear_complete(run_dir: str | os.PathLike) -> None:
    """Remove the completion mark before a run directory is rewritten."""
    with contextlib.suppress(FileNotFoundError):
        (Path(run_dir) / COMPLETE_MARK).unlink()
