"""Run every shipped mission with a fixed seed and save or compare its result.json (behaviour check).

    python scripts/seeded_results.py save DIR      # write DIR/<mission>.json for every shipped mission
    python scripts/seeded_results.py compare DIR   # run again and diff against DIR; exit 1 on any change

Fields that say where or how fast a run went (wall time, output paths, the code version) are dropped;
everything the mission decided (plans, detections, path lengths, failure modes, ticks) must match.
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import tempfile
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

MISSIONS = ("lidar_cpp", "visual_cpp", "live", "live_realloc", "live_short", "team_a1_can")
SEED = 1
VOLATILE = {"wall_time", "files", "map", "code_version", "version", "command", "out_dir", "world_file"}


def normalise(record):
    if isinstance(record, dict):
        return {k: normalise(v) for k, v in sorted(record.items()) if k not in VOLATILE}
    if isinstance(record, list):
        return [normalise(v) for v in record]
    return record


def run_one(mission: str) -> dict:
    with tempfile.TemporaryDirectory() as tmp:
        cmd = [sys.executable, "-m", "live_bt.cli", "run", mission, "--seed", str(SEED), "--quiet", "--out", tmp]
        proc = subprocess.run(cmd, capture_output=True, text=True)
        if proc.returncode not in (0, 1):
            raise SystemExit(f"{mission}: live-bt run exited {proc.returncode}\n{proc.stderr[-2000:]}")
        return normalise(json.loads((Path(tmp) / "result.json").read_text()))


def diff(a, b, where="") -> list[str]:
    if isinstance(a, dict) and isinstance(b, dict):
        out = []
        for k in sorted(set(a) | set(b)):
            if k not in a or k not in b:
                out.append(f"{where}.{k}: only in {'after' if k in b else 'before'}")
            else:
                out += diff(a[k], b[k], f"{where}.{k}")
        return out
    if isinstance(a, list) and isinstance(b, list):
        if len(a) != len(b):
            return [f"{where}: {len(a)} items before, {len(b)} after"]
        return [d for i, (x, y) in enumerate(zip(a, b)) for d in diff(x, y, f"{where}[{i}]")]
    return [] if a == b else [f"{where}: {a!r} -> {b!r}"]


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("action", choices=("save", "compare"))
    p.add_argument("dir", type=Path)
    p.add_argument("--missions", nargs="*", default=list(MISSIONS))
    p.add_argument("--jobs", type=int, default=2)
    args = p.parse_args()
    with ThreadPoolExecutor(args.jobs) as pool:
        results = dict(zip(args.missions, pool.map(run_one, args.missions)))
    changed = 0
    for name, rec in results.items():
        path = args.dir / f"{name}.json"
        if args.action == "save":
            args.dir.mkdir(parents=True, exist_ok=True)
            path.write_text(json.dumps(rec, indent=1, sort_keys=True) + "\n")
            print(f"{name}: saved ({'success' if rec['success'] else rec['failure_mode']}, end {rec['end_time']} s)")
            continue
        before = json.loads(path.read_text())
        d = diff(before, rec)
        changed += bool(d)
        print(f"{name}: {'identical' if not d else f'{len(d)} differences'}")
        for line in d[:20]:
            print(f"    {line}")
    return 1 if changed else 0


if __name__ == "__main__":
    sys.exit(main())
