"""`live-bt bench` on another world (--world) and other mission files (--missions): the world reaches every
trial and the oracle, the report names it by sha256, a resume on another world is refused."""

from __future__ import annotations

import csv
import hashlib
import io
import json
import re
import shutil
from pathlib import Path

import pytest
import yaml

from live_bt import cli as live_bt_cli
from live_bt.experiment import cli, oracle
from live_bt.experiment.inputs import RECORD
from live_bt.mission.loader import load_mission
from live_bt.mission.problems import ValidationFailed

REPO = Path(__file__).resolve().parents[2]
SHIPPED = REPO / "missions"

ROOM_MAP = "0.0, 0.0, 12.0, 0.0\n12.0, 0.0, 12.0, 8.0\n12.0, 8.0, 0.0, 8.0\n0.0, 8.0, 0.0, 0.0\n6.0, 0.0, 6.0, 5.0\n"
ROOM = {
    "name": "room",
    "map": "room.vectormap.txt",
    "target_size": [0.55, 0.35],
    "targets": {"Left Corner": {"x": 2.0, "y": 1.5, "yaw_deg": 0, "difficulty": "easy"},
                "Right Corner": {"x": 10.0, "y": 1.5, "yaw_deg": 0, "difficulty": "hard"}},
    "initial_conditions": [{"name": "IC1", "a1": {"x": 3.0, "y": 6.5, "yaw_deg": 0},
                            "hsr": {"x": 9.0, "y": 6.5, "yaw_deg": 180}}],
    "target_sets": [["Left Corner", "Right Corner"], ["Right Corner"]],
}


def room_world(folder: Path, **changes) -> Path:
    """Two rooms behind a half wall, 12 m x 8 m: one initial condition, two target sets; fast to search."""
    folder.mkdir(parents=True, exist_ok=True)
    (folder / "room.vectormap.txt").write_text(ROOM_MAP)
    path = folder / "world.yaml"
    path.write_text(yaml.safe_dump({**ROOM, **changes}, sort_keys=False))
    return path


def sha(path: Path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


def world_trial(trial, trial_dir, inputs) -> dict:
    """A tiny trial that loads its mission the way the real one does and reports which world it got."""
    mission = inputs.load(trial.setting)
    found = trial.setting != "lidar_cpp"
    return {"success": found, "failure_mode": None if found else "Path Failure", "world": mission.world.name,
            "world_file": str(mission.world_path), "mission_file": str(mission.path),
            "targets": [{"name": t, "difficulty": "easy", "found": found}
                        for t in mission.world.target_sets[trial.target_set - 1]],
            "robots": {"a1": {"path_length_true_m": 3.0}, "hsr": {"path_length_true_m": 2.0}},
            "path_length_total_true_m": 5.0}


def recording_oracle(seen: list):
    """An oracle factory that records the inputs it is handed; its length is 1 m on the room world, else 99 m."""
    def make(out_dir, inputs):
        seen.append(inputs)

        def annotate(results):
            for r in results:
                r["oracle_length"] = 1.0 if inputs.load(r["setting"]).world.name == "room" else 99.0
        return annotate
    return make


def rows(out: Path) -> list[dict]:
    return list(csv.DictReader(io.StringIO((out / "trials.csv").read_text())))


def results(out: Path) -> list[dict]:
    return [json.loads(p.read_text()) for p in sorted((out / "trials").glob("*/*/result.json"))]


def run(argv: list[str], trial_fn=world_trial, oracle_fn=None) -> int:
    return cli.main([*argv, "--no-progress"], trial_fn=trial_fn, oracle=oracle_fn)


def test_loader_world_override(tmp_path):
    world = room_world(tmp_path / "room")
    m = load_mission("live", world_override=world)
    assert m.world_path == world.resolve() and m.world.name == "room" and len(m.world.target_sets) == 2
    assert load_mission("live").world.name == "apartment"            # the mission file itself is unchanged
    with pytest.raises(ValidationFailed, match="world file not found"):
        load_mission("live", world_override=tmp_path / "nowhere.yaml")


def test_world_reaches_every_trial_worker_and_the_oracle(tmp_path):
    world = room_world(tmp_path / "room")
    out = tmp_path / "bench"
    seen: list = []
    assert run(["--world", str(world), "--out", str(out), "--jobs", "2"], oracle_fn=recording_oracle(seen)) == 0
    res = results(out)
    # the grid is the world's: 4 settings x its 1 initial condition x its 2 target sets x 1 seed
    assert len(res) == 4 * 1 * 2 and {r["initial_condition"] for r in res} == {1}
    assert {r["target_set"] for r in res} == {1, 2}
    assert {r["world_file"] for r in res} == {str(world.resolve())} and {r["world"] for r in res} == {"room"}
    assert {Path(r["mission_file"]).name for r in res} == {f"{s}.yaml" for s in cli.SETTINGS}
    assert [i.world for i in seen] == [world]
    assert {r["oracle_length"] for r in rows(out)} == {"1.0"}


def test_default_oracle_computes_on_the_override_world(tmp_path, monkeypatch):
    world = room_world(tmp_path / "room")
    got = []
    monkeypatch.setattr(oracle, "oracle_length",
                        lambda mission, ic, ts, seed=0: got.append((mission.world.name, ic, ts)) or 2.5)
    out = tmp_path / "bench"
    assert run(["--world", str(world), "--out", str(out), "--settings", "live"], oracle_fn=cli.default_oracle) == 0
    assert sorted(got) == [("room", 1, 1), ("room", 1, 2)]
    assert {r["oracle_length"] for r in rows(out)} == {"2.5"}
    assert json.loads((out / "oracle.json").read_text()) == {"ic1_ts1": 2.5, "ic1_ts2": 2.5}


def test_summary_and_report_name_the_world_by_sha256(tmp_path):
    world = room_world(tmp_path / "room")
    out = tmp_path / "bench"
    assert run(["--world", str(world), "--out", str(out), "--quick"]) == 0
    summary = json.loads((out / "summary.json").read_text())
    w = summary["world"]
    assert (w["name"], Path(w["path"]).resolve(), w["sha256"]) == ("room", world.resolve(), sha(world))
    assert w["map"]["sha256"] == sha(world.parent / "room.vectormap.txt")
    live = summary["missions"]["live"]
    assert Path(live["path"]).resolve() == (SHIPPED / "live.yaml").resolve()
    assert live["sha256"] == sha(SHIPPED / "live.yaml")
    assert {Path(f["path"]).name for f in live["files"]} == {"live.yaml", "apartment_team.yaml", "search.yaml",
                                                         "subtrees.yaml"}
    report = (out / "report.md").read_text()
    assert "World: **room**" in report and sha(world) in report and w["map"]["sha256"] in report
    assert f"| live | `{live['path']}` | `{live['sha256']}` |" in report
    assert json.loads((out / RECORD).read_text())["world"] == w


def test_bad_or_invalid_world_fails_before_any_trial(tmp_path, capsys):
    out = tmp_path / "bench"
    assert run(["--world", str(tmp_path / "nowhere.yaml"), "--out", str(out)]) == 2
    assert "world file not found" in capsys.readouterr().err
    bad = room_world(tmp_path / "bad", target_size=[0.55])
    assert run(["--world", str(bad), "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert re.search(rf"{re.escape(str(bad))}:\d+:\d+: 'target_size'", err)        # file:line of the world
    assert not out.exists()


def test_missions_dir(tmp_path, capsys):
    folder = tmp_path / "missions"
    shutil.copytree(SHIPPED, folder, ignore=shutil.ignore_patterns("__pycache__", "*.py"))
    (folder / "live_realloc.yaml").unlink()
    out = tmp_path / "bench"
    assert run(["--missions", str(folder), "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert "no mission file for setting(s) live_realloc (expected live_realloc.yaml)" in err
    found = err.split("found: ", 1)[1]
    assert all(f"{s}.yaml" in found for s in ("lidar_cpp", "visual_cpp", "live")) and "live_realloc" not in found
    # --settings takes the names present in the folder, and --world combines with it
    world = room_world(tmp_path / "room")
    argv = ["--missions", str(folder), "--world", str(world), "--settings", "live_short,lidar_cpp", "--out", str(out)]
    assert run(argv) == 0
    res = results(out)
    assert {r["setting"] for r in res} == {"live_short", "lidar_cpp"} and {r["world"] for r in res} == {"room"}
    assert {Path(r["mission_file"]).parent for r in res} == {folder.resolve()}
    assert run(["--missions", str(tmp_path / "none"), "--out", str(out)]) == 2
    assert "not a folder" in capsys.readouterr().err


def test_missions_dir_of_different_worlds_needs_world(tmp_path, capsys):
    folder = tmp_path / "missions"
    shutil.copytree(SHIPPED, folder, ignore=shutil.ignore_patterns("__pycache__", "*.py"))
    room_world(folder / "room")
    text = (folder / "live.yaml").read_text()
    (folder / "live.yaml").write_text(text + "\nworld: room/world.yaml\n")
    assert run(["--missions", str(folder), "--out", str(tmp_path / "bench")]) == 2
    assert "must share a world" in capsys.readouterr().err


def test_resume_on_another_world_is_refused(tmp_path, capsys):
    out = tmp_path / "bench"
    room = room_world(tmp_path / "room")
    assert run(["--quick", "--out", str(out)]) == 0                   # the shipped missions' apartment
    before = sorted(p.name for p in (out / "trials").glob("*/*"))
    capsys.readouterr()
    assert run(["--world", str(room), "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert "holds a bench of another world: world 'apartment'" in err and "this bench runs world 'room'" in err
    assert "choose another --out" in err
    assert sorted(p.name for p in (out / "trials").glob("*/*")) == before
    # the same world resumes; an edited world file is another world
    assert run(["--quick", "--out", str(out)]) == 0
    assert "(0 run, 8 resumed" in capsys.readouterr().out
    out2 = tmp_path / "bench_room"
    assert run(["--world", str(room), "--out", str(out2), "--quick"]) == 0
    room.write_text(room.read_text().replace("yaw_deg: 180", "yaw_deg: 90"))
    assert run(["--world", str(room), "--out", str(out2), "--quick"]) == 2
    assert "holds a bench of another world" in capsys.readouterr().err


def test_unrecorded_trials_are_taken_as_the_shipped_world(tmp_path, capsys):
    out = tmp_path / "bench"
    assert run(["--quick", "--out", str(out)]) == 0
    (out / RECORD).unlink()
    assert run(["--world", str(room_world(tmp_path / "room")), "--out", str(out)]) == 2
    assert "holds trials without a world record" in capsys.readouterr().err
    assert run(["--quick", "--out", str(out)]) == 0 and (out / RECORD).is_file()


@pytest.mark.slow
def test_end_to_end_on_a_small_world(tmp_path, capfd):
    """Real trials and the real oracle on the two-room world, through `live-bt bench` with two workers: every
    setting finds both targets, quickly, and the pool's shutdown prints no worker traceback."""
    world = room_world(tmp_path / "room", target_sets=[["Left Corner", "Right Corner"]])
    out = tmp_path / "bench"
    assert live_bt_cli.main(["bench", "--world", str(world), "--out", str(out), "--jobs", "2", "--no-progress"]) == 0
    assert "Traceback" not in capfd.readouterr().err
    res = results(out)
    assert len(res) == 4 and {r["world"] for r in res} == {"room"}
    assert all(r["initial_condition"] == 1 and r["target_set"] == 1 for r in res)
    table = rows(out)
    assert all(float(r["oracle_length"]) > 0 for r in table)
    assert json.loads((out / "summary.json").read_text())["world"]["sha256"] == sha(world)
