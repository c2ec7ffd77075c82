"""write_run: a run directory (result.json, trajectory.png, entropy.png, bag/) written atomically.

Every file goes through temp + fsync + rename, the bag directory is built beside its final name and
renamed into place, and ``COMPLETE`` is written last: a directory without it is an interrupted run.
"""

from __future__ import annotations

import os
import shutil
import tempfile
from pathlib import Path
from typing import Any

from .atomic import _fsync_dir, clear_complete, mark_complete, write_json
from .run_log import RunLog

RESULT_FILE = "result.json"
TRAJECTORY_PNG = "trajectory.png"
ENTROPY_PNG = "entropy.png"
BAG_DIR = "bag"


def write_run(out_dir: str | os.PathLike, run_log: RunLog, result: dict, world: Any = None, plots: bool = True,
              bag: bool = True, extra_files: dict[str, str] | None = None, bag_stream: Any = None) -> Path:
    """Write the run directory and mark it complete; returns its path. ``world`` defaults to the log's;
    ``extra_files`` (role -> name) lists files already written into it (the events stream); ``bag_stream``
    (a bag_writer.BagStream) is the bag written as the run went, finished here instead of built anew."""
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    clear_complete(out)
    if world is not None:
        run_log.set_world(world)
    files = {"result": RESULT_FILE, **(extra_files or {})}
    if plots:
        from .plots import plot_entropy, plot_trajectory  # matplotlib: about a second, runs without plots skip it

        plot_trajectory(out / TRAJECTORY_PNG, run_log, result)
        plot_entropy(out / ENTROPY_PNG, run_log, result)
        files.update(trajectory=TRAJECTORY_PNG, entropy=ENTROPY_PNG)
    if bag:
        write_bag_atomically(out / BAG_DIR, run_log, bag_stream)
        files["bag"] = BAG_DIR
    result = dict(result)
    result.setdefault("files", files)
    write_json(out / RESULT_FILE, result)
    mark_complete(out)
    return out


def write_bag_atomically(bag_dir: Path, run_log: RunLog, bag_stream: Any = None) -> Path:
    """Build the bag (from ``run_log``, or by finishing ``bag_stream``) in a temporary sibling directory, then swap
    it into place."""
    from .bag_writer import write_bag  # rosbags: 0.1-0.3 s to import, runs without a bag skip it

    tmp_parent = Path(tempfile.mkdtemp(prefix=f".{bag_dir.name}.", dir=bag_dir.parent))
    try:
        build = tmp_parent / bag_dir.name
        built = write_bag(build, run_log) if bag_stream is None else bag_stream.finish(build)
        for f in built.iterdir():
            with open(f, "rb") as fh:
                os.fsync(fh.fileno())
        old = None
        if bag_dir.exists():
            old = bag_dir.with_name(f".{bag_dir.name}.old")
            if old.exists():
                shutil.rmtree(old)
            os.replace(bag_dir, old)
        os.replace(built, bag_dir)
        _fsync_dir(bag_dir.parent)
        if old is not None:
            shutil.rmtree(old, ignore_errors=True)
    finally:
        shutil.rmtree(tmp_parent, ignore_errors=True)
    return bag_dir
