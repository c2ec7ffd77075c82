"""What live_realloc's after-coverage branch (InspectRemaining) meets, trial by trial: a diagnosis, not a bench.

Runs a mission (default live_realloc) tick by tick on the given trials and records, for each robot whose
coverage ends while objects are missing: when, what the server then holds open (inspection regions, unconfirmed
tracks, and those old enough to be offered), what InspectRemaining did (visits, how it ended), and what opened
later while the robot sat done. Prints one JSON line per trial; ``--tally FILE...`` sums such lines up.

    python scripts/after_coverage_probe.py --world missions/apartment/world.yaml --ics 1,2 --target-sets 1
"""

from __future__ import annotations

import argparse
import json
from collections import Counter
from pathlib import Path
from typing import Any

from live_bt.bt.verify_nodes import InspectRemaining
from live_bt.executive.assembly import choose_run
from live_bt.executive.mission_run import MissionRun
from live_bt.mission.loader import load_mission, shipped_missions


def _open_counts(server) -> dict[str, int]:
    late = server.clock.now() - server.config.verify_after
    tracks = server.verify.available()
    return {"regions_open": len(server.registry.available()),
            "tracks_open": len(tracks),
            "tracks_offerable": sum(1 for r in tracks if r.last_seen <= late)}


def probe(mission_path: Path, world: Path | None, ic: int, ts: int, seed: int) -> dict[str, Any]:
    """One trial; see the module docstring."""
    mission = load_mission(mission_path, world_override=world)
    run = MissionRun(choose_run(mission, seed, ic, ts))
    server = run.server
    calls: dict[str, list[dict[str, Any]]] = {}
    original = InspectRemaining.update

    def update(self):                       # every tick of the after-coverage node, with what the server holds
        status = original(self)
        calls.setdefault(self.ctx.name, []).append(
            {"t": round(server.clock.now(), 1), "status": str(status.value), "kind": self.kind,
             "claim": self.region, **_open_counts(server)})
        return status

    InspectRemaining.update = update        # type: ignore[method-assign]
    done_at: dict[str, float] = {}
    reason = None
    later: dict[str, Counter] = {}
    try:
        while True:
            reason = run.step()
            now = server.clock.now()
            for rt in run.runtimes:
                if rt.finished and rt.name not in done_at:
                    done_at[rt.name] = now
                    later[rt.name] = Counter()
                elif rt.name in done_at and not server.done():
                    c = _open_counts(server)
                    for k, v in c.items():
                        later[rt.name][k] = max(later[rt.name][k], v)
            if reason is not None:
                break
    finally:
        InspectRemaining.update = original  # type: ignore[method-assign]
    robots = {}
    for rt in run.runtimes:
        ticks = calls.get(rt.name, [])
        first = ticks[0] if ticks else None
        robots[rt.name] = {
            "failed": rt.ctx.failed, "done_at": done_at.get(rt.name),
            "after_coverage_ticks": len(ticks), "at_coverage_end": first,
            "visits": sorted({(c["kind"], c["claim"]) for c in ticks if c["claim"] is not None}),
            "last": ticks[-1] if ticks else None,
            "max_open_while_done": dict(later.get(rt.name, {}))}
    return {"ic": ic, "ts": ts, "seed": seed, "end": reason, "t_end": round(server.clock.now(), 1),
            "time_limit": run.time_limit, "found": len(server.confirmed_objects()), "total": server.objects_total,
            "robots": robots}


def tally(files: list[Path]) -> dict[str, int]:
    """Over the trials in probe output ``files``: the robots whose coverage ended with objects missing, what
    the server held open for them then, and what opened while they sat done."""
    out: Counter = Counter()
    for f in files:
        for line in f.read_text().splitlines():
            trial = json.loads(line)
            out["trials"] += 1
            ends = [r for r in trial["robots"].values() if r["at_coverage_end"] is not None]
            out["trials_with_a_coverage_end_objects_missing"] += bool(ends)
            out["trials_failed"] += trial["found"] < trial["total"]
            for r in ends:
                start = r["at_coverage_end"]
                out["coverage_ends_objects_missing"] += 1
                out["ended_in_first_tick"] += r["after_coverage_ticks"] == 1 and start["status"] == "SUCCESS"
                out["with_region_or_offerable_track_then"] += bool(start["regions_open"] or start["tracks_offerable"])
                out["with_unconfirmed_track_then"] += bool(start["tracks_open"])
                out["with_visits"] += bool(r["visits"])
                out["visits"] += len(r["visits"])
                later = r["max_open_while_done"]
                out["offerable_work_while_done"] += bool(later.get("regions_open") or later.get("tracks_offerable"))
    return dict(out)


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--tally", nargs="+", type=Path, help="sum up probe output files instead of running")
    p.add_argument("--mission", default="live_realloc")
    p.add_argument("--world", type=Path)
    p.add_argument("--ics", default="1")
    p.add_argument("--target-sets", default="1")
    p.add_argument("--seed", type=int, default=0)
    a = p.parse_args()
    if a.tally:
        print(json.dumps(tally(a.tally), indent=1))
        return
    path = shipped_missions().get(a.mission, Path(a.mission))
    for ic in map(int, a.ics.split(",")):
        for ts in map(int, a.target_sets.split(",")):
            print(json.dumps(probe(Path(path), a.world, ic, ts, a.seed), default=str), flush=True)


if __name__ == "__main__":
    main()
