"""The object tracks' evidence, calibrated and measured on the detector's calibration scenario (not a bench world).

Scenario (plugins/sim/live_bt_sim/calibration/detector.yaml): one suitcase in room 0, a black bag (decoy,
factor 0.3) in room 1; the default HSR sweeps both rooms in coverage lanes 1 m apart, one camera frame per
0.2 s step; what the server would get each frame: the camera FoV from the pose estimate and the detections.

Calibration (seeds 0..N-1): P_D per 0.5 m range bin = frames with a target detection / frames that had the
target in view by the server's own test (ObjectTracks.look's: ``edge_margin`` inside the FoV, line of sight on
the static map), over the sweeps and over N rig runs (the HSR driving to viewpoints 1-4 m from the suitcase,
facing it: frames at every range, where the lanes give few beyond 3 m), also split by whether the centre lies
within ``edge_margin`` of the FoV's edge (why the miss update skips those); the false-alarm density = false
alarms / camera area seen (the FoV up to the first wall, by 33 rays a frame).
Evaluation (other seeds, N runs from 1000): the frames replayed into the tracks of this checkout (also
without its look-alike hypothesis) and of ``--before`` (a git revision's object_tracks.py: the count rule):
false confirmations (a confirmed track of the class farther than 1.5 m from the target) per hour of camera
time, and the target's time from its first detection to its confirmation (median, p90). Last line:
``false_confirmations_per_hour``.
Usage: python benchmarks/track_calibration.py [--runs 10] [--before 4f454c2]
"""

from __future__ import annotations

import argparse
import importlib.util
import math
import pickle
import subprocess
import sys
import tempfile
from dataclasses import replace
from pathlib import Path

import numpy as np
from live_bt_sim.calibration import DETECTOR, drive, lane_goals, robot
from live_bt_sim.models import default_model

from live_bt.fov import camera_triangle
from live_bt.geometry import Pose2D
from live_bt.maps.raycast import RayCaster
from live_bt.team.object_tracks import ObjectTracks, TrackParams
from live_bt.world.loader import load_world

STEP = 0.2          # s: one camera frame (5 Hz)
TRUE_RADIUS = 1.5   # m: a confirmed track this close to the target is it (the scorer's radius)
ROOM_AREA = 2 * 6.0 * 6.0   # m^2: the two rooms swept, for the tracks' prior object density (1 object)


def rig_goals(r, world, seed: int, per_target: int = 24) -> list[Pose2D]:
    """A calibration rig's viewpoints: reachable poses 1-4 m from the target on its room's floor, facing it, in
    a random order (frames at every range the camera detects at, where lanes give few beyond 3 m)."""
    rng = np.random.default_rng(seed)
    cells = np.argwhere(r.navgrid.free)
    xy = r.navgrid.cell_to_world(cells[:, 0], cells[:, 1])
    (loc,) = [world.targets[n] for n in world.target_sets[0]]
    d = np.hypot(xy[:, 0] - loc.x, xy[:, 1] - loc.y)
    pool = xy[(d >= 1.0) & (d <= 4.0) & ((xy[:, 1] > 7.0) == (loc.y > 7.0))]
    pick = pool[rng.choice(len(pool), size=min(per_target, len(pool)), replace=False)]
    return [Pose2D(float(x), float(y), math.atan2(loc.y - y, loc.x - x)) for x, y in pick]


def record(world, seed: int, rig: bool = False) -> list[tuple]:
    """One sweep: per step (stamp, camera FoV from the estimate, [(detection, source)]); the lanes of rooms 0
    and 1, or (``rig``) the rig's viewpoints."""
    r, sim, clock = robot(world, "hsr", seed, Pose2D(1.0, 7.0, 0.0), target_set=1)
    cam = r.model.camera
    steps: list[tuple] = []
    sources: dict[int, str] = {}

    def on_step(now: float) -> None:
        for src in sim.truth.detections[len(sources):]:
            sources[id(src.detection)] = src.source
        est = r.pose().pose
        dets = [(d, sources.get(id(d), "?")) for d in r.detections()]
        steps.append((now, camera_triangle(est, cam.hfov, cam.max_range), est, dets))

    drive(r, sim, clock, rig_goals(r, world, seed) if rig else lane_goals(rooms=(0, 1)), step=STEP, on_step=on_step)
    return steps


def recorded(world, seed: int, cache: Path | None, rig: bool = False) -> list[tuple]:
    """``record(world, seed, rig)``, kept in (and read back from) ``cache`` when given."""
    if cache is None:
        return record(world, seed, rig)
    path = cache / f"{'rig' if rig else 'sweep'}_{seed}.pickle"
    if path.exists():
        return pickle.loads(path.read_bytes())
    steps = record(world, seed, rig)
    cache.mkdir(parents=True, exist_ok=True)
    path.write_bytes(pickle.dumps(steps))
    return steps


def seen_area(caster: RayCaster, est: Pose2D, hfov: float, max_range: float, rays: int = 33) -> float:
    """Area of the camera triangle up to the first wall (a fan of ``rays`` rays)."""
    rel = np.linspace(-hfov / 2, hfov / 2, rays)
    reach = max_range / np.cos(rel)
    r, _ = caster.cast(est.x, est.y, est.yaw + rel, 0.0, float(reach.max()))
    r = np.minimum(r, reach)
    return float(0.5 * np.sum(r[:-1] * r[1:]) * math.sin(hfov / (rays - 1)))


def in_view(tracks: ObjectTracks, relaxed: ObjectTracks, fov, xy: np.ndarray) -> str | None:
    """How the server's test (ObjectTracks.in_view) sees point ``xy``: 'in' view, at the 'edge' (in view of
    ``relaxed``, the same test without the edge margin), or None (out)."""
    if tracks.in_view(fov, xy)[0]:
        return "in"
    return "edge" if relaxed.in_view(fov, xy)[0] else None


def turn_rates(steps: list[tuple]) -> list[float]:
    """Each frame's yaw rate from the pose estimates (what the server differences); 0 for the first."""
    out = [0.0]
    for (t0, _f0, e0, _d0), (t1, _f1, e1, _d1) in zip(steps, steps[1:]):
        out.append(math.remainder(e1.yaw - e0.yaw, math.tau) / max(t1 - t0, 1e-9))
    return out


def rates(world, runs: list[list[tuple]], params: TrackParams, xy: np.ndarray, source: str
          ) -> tuple[np.ndarray, np.ndarray, int, int]:
    """Frames with a detection from ``source`` over frames with ``xy`` in view, per range bin; and at the edge."""
    segs = np.asarray(world.map.segments, dtype=float).reshape(-1, 4)
    tracks = ObjectTracks(params, segs, object_density=1.0)
    relaxed = ObjectTracks(replace(params, edge_margin=0.0), segs, object_density=1.0)
    nbins = len(params.p_detect)
    looks, hits = np.zeros(nbins), np.zeros(nbins)
    edge_looks = edge_hits = 0
    for steps in runs:
        for (_t, fov, _est, dets), rate in zip(steps, turn_rates(steps)):
            if abs(rate) > params.max_turn_rate:
                continue            # blurred: the server counts no miss there
            seen = in_view(tracks, relaxed, fov, xy)
            if seen is None:
                continue
            hit = any(src == source for _d, src in dets)
            if seen == "edge":
                edge_looks += 1
                edge_hits += hit
                continue
            k = int(math.hypot(xy[0, 0] - fov.origin[0], xy[0, 1] - fov.origin[1]) // params.p_detect_bin)
            if k < nbins:
                looks[k] += 1
                hits[k] += hit
    return hits, looks, edge_hits, edge_looks


def model_check(world, runs: list[list[tuple]], params: TrackParams, xy: np.ndarray, width: float = 0.1) -> None:
    """How well the table predicts the hit rate in ``width`` m slices: read between bin centres (what the tracks
    use) and as each bin's one value, weighted mean absolute error over slices with 20 or more frames."""
    slices = len(params.p_detect) * round(params.p_detect_bin / width)
    hits, looks, _, _ = rates(world, runs, replace(params, p_detect=[0.5] * slices, p_detect_bin=width), xy, "target")
    err = {"between centres": 0.0, "per bin": 0.0}
    n, far = 0.0, []
    for k in np.flatnonzero(looks >= 20):
        d = (k + 0.5) * width
        obs = hits[k] / looks[k]
        read, flat = params.detect_probability(d), params.p_detect[int(d // params.p_detect_bin)]
        err["between centres"] += looks[k] * abs(read - obs)
        err["per bin"] += looks[k] * abs(flat - obs)
        n += looks[k]
        if d % params.p_detect_bin > params.p_detect_bin / 2 and d > 2.5:
            lo, hi = d - width / 2, d + width / 2
            far.append(f"{lo:.1f}-{hi:.1f} m {obs:.2f} ({int(looks[k])}): {read:.2f} / {flat:.2f}")
    print("  P_D read: weighted mean abs error over 0.1 m slices, between centres "
          f"{err['between centres'] / max(n, 1):.3f}, per bin {err['per bin'] / max(n, 1):.3f}; far halves of bins "
          "beyond 2.5 m, observed (frames): between centres / per bin: " + "; ".join(far))


def calibrate(world, runs: list[list[tuple]], rigs: list[list[tuple]], params: TrackParams) -> None:
    caster = RayCaster(np.asarray(world.map.segments, dtype=float).reshape(-1, 4))
    cam = default_model("hsr").camera
    (loc,) = [world.targets[n] for n in world.target_sets[0]]
    frames = sum(len(s) for s in runs)
    print(f"calibration: {len(runs)} runs, {frames} frames ({frames * STEP / 3600:.2f} h of camera time), and "
          f"{len(rigs)} rig runs ({sum(len(s) for s in rigs)} frames) for P_D")
    hits, looks, eh, el = rates(world, runs + rigs, params, np.array([[loc.x, loc.y]]), "target")
    pd = hits / np.maximum(looks, 1)
    for k in range(len(pd)):
        lo = k * params.p_detect_bin
        print(f"  P_D at {lo:.1f}-{lo + params.p_detect_bin:.1f} m: {pd[k]:.3f} ({int(hits[k])} / {int(looks[k])} "
              f"frames in view)   default {params.p_detect[k]}")
    model_check(world, runs + rigs, params, np.array([[loc.x, loc.y]]))
    print(f"  within {params.edge_margin} m of the FoV's edge: {eh / max(el, 1):.3f} ({eh} / {el}; no miss "
          "counted there)")
    (decoy,) = world.decoys
    dh, dl, _, _ = rates(world, runs, params, decoy.polygon.mean(axis=0).reshape(1, 2), "decoy")
    expected = float(np.sum(dl * pd))            # hits a target would have given in the decoy's frames
    print(f"  look-alike ({decoy.name}): {int(dh.sum())} hits in {int(dl.sum())} frames in view, a target's P_D "
          f"there gives {expected:.1f}: factor {dh.sum() / max(expected, 1e-9):.3f} "
          f"(default {params.lookalike_factor})")
    false_alarms, area = 0, 0.0
    for steps in runs:
        for _t, _fov, est, dets in steps:
            area += seen_area(caster, est, cam.hfov, cam.max_range)
            false_alarms += sum(src == "none" for d, src in dets if d.label == world.target_class)
    print(f"  false alarms: {false_alarms} in {area:.0f} m^2 of camera view: {false_alarms / max(area, 1e-9):.2e} "
          f"per m^2 per frame (default {params.false_alarm_density:.2e})")


def replay(module, steps: list[tuple], world, new: bool, **params) -> dict:
    """Feed one sweep into a track store (TrackParams ``params``); the confirmed tracks scored against the truth."""
    segs = np.asarray(world.map.segments, dtype=float).reshape(-1, 4)
    if new:
        tracks = module.ObjectTracks(module.TrackParams(**params), segs, object_density=1.0 / ROOM_AREA)
    else:
        tracks = module.ObjectTracks()
    (loc,) = [world.targets[n] for n in world.target_sets[0]]
    first = None
    for (_t, fov, _est, dets), rate in zip(steps, turn_rates(steps)):
        touched = set()
        for d, src in dets:
            touched.add(tracks.add(d).id)
            if src == "target" and first is None and d.label == world.target_class:
                first = d.stamp
        if new:
            tracks.look(fov, touched, turn_rate=rate)
    conf = tracks.confirmed(world.target_class)
    true = [t for t in conf if math.hypot(t.x - loc.x, t.y - loc.y) <= TRUE_RADIUS]
    dx, dy = world.decoys[0].polygon.mean(axis=0)
    at_decoy = [t for t in conf if t not in true and math.hypot(t.x - dx, t.y - dy) <= TRUE_RADIUS]
    delay = (min(t.confirmed_at for t in true) - first) if true and first is not None else None
    return {"false": len(conf) - len(true), "decoy": len(at_decoy), "delay": delay, "seen": first is not None,
            "deleted": getattr(tracks, "deleted", 0)}


def load_before(rev: str):
    """``rev``'s live_bt/team/object_tracks.py as a module of this package (its relative imports resolve)."""
    root = Path(__file__).resolve().parents[1]
    text = subprocess.run(["git", "show", f"{rev}:live_bt/team/object_tracks.py"], cwd=root, check=True,
                          capture_output=True, text=True).stdout
    path = Path(tempfile.mkdtemp()) / "object_tracks_before.py"
    path.write_text(text)
    spec = importlib.util.spec_from_file_location("live_bt.team.object_tracks_before", path)
    assert spec is not None and spec.loader is not None
    mod = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = mod
    spec.loader.exec_module(mod)
    return mod


def summary(name: str, results: list[dict], hours: float) -> float:
    false = sum(r["false"] for r in results)
    delays = np.array([r["delay"] for r in results if r["delay"] is not None])
    seen = sum(r["seen"] for r in results)
    rate = false / hours
    med = f"{np.median(delays):.1f}" if len(delays) else "-"
    p90 = f"{np.percentile(delays, 90):.1f}" if len(delays) else "-"
    print(f"{name}: {false} false confirmations ({sum(r['decoy'] for r in results)} at the decoy) in {hours:.2f} h "
          f"({rate:.2f} per hour); target confirmed in "
          f"{len(delays)} of {seen} runs that detected it, first detection to confirmation median {med} s, p90 "
          f"{p90} s; {sum(r['deleted'] for r in results)} tracks deleted")
    return rate


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=10)
    ap.add_argument("--before", default="4f454c2", help="git revision of the count rule to compare with")
    ap.add_argument("--cache", type=Path, help="keep the recorded sweeps in this directory (re-used when there)")
    args = ap.parse_args()
    world = load_world(DETECTOR)
    params = TrackParams()
    calibrate(world, [recorded(world, seed, args.cache) for seed in range(args.runs)],
              [recorded(world, seed, args.cache, rig=True) for seed in range(args.runs)], params)
    evaluation = [recorded(world, 1000 + seed, args.cache) for seed in range(args.runs)]
    hours = sum(len(s) for s in evaluation) * STEP / 3600
    before = load_before(args.before)
    summary(f"before ({args.before}: count rule)", [replay(before, s, world, False) for s in evaluation], hours)
    import live_bt.team.object_tracks as now_mod
    summary("after, without the look-alike hypothesis (lookalike_factor 0)",
            [replay(now_mod, s, world, True, lookalike_factor=0.0) for s in evaluation], hours)
    rate = summary("after (SPRT)", [replay(now_mod, s, world, True) for s in evaluation], hours)
    print(f"false_confirmations_per_hour: {rate:.2f} per_hour")


if __name__ == "__main__":
    main()
