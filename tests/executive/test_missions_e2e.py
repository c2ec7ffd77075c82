"""Whole missions in simulation, each shipped mission to its end (short time limits keep this file quick)."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
import yaml

from live_bt.cli import main as cli_main
from live_bt.executive.mission_run import run_mission
from live_bt.mission.loader import shipped_missions

MISSIONS = shipped_missions()["live"].parent
COMMON = MISSIONS / "common" / "apartment_team.yaml"


def _mission(tmp_path: Path, base: str, team_params: dict[str, dict] | None = None, world: Path | None = None,
             name: str = "variant") -> Path:
    """A mission file that includes a shipped one, with the team's plugin params (and world, copied beside it:
    a mission reads files only in its own folder tree) replaced."""
    doc: dict = {"name": name, "include": [str(MISSIONS / f"{base}.yaml")]}
    if team_params:
        team = yaml.safe_load(COMMON.read_text())["team"]
        for robot in team:
            robot["params"] = team_params.get(robot["name"], {})
        doc["team"] = team
    if world is not None:
        (tmp_path / "world.yaml").write_text(world.read_text())
        doc["world"] = "world.yaml"
    path = tmp_path / f"{name}.yaml"
    path.write_text(yaml.safe_dump(doc))
    return path


@pytest.fixture(scope="module")
def easy_world(tmp_path_factory) -> Path:
    """The apartment with one target set: the easy Hall Open Floor suitcase, close to initial condition 0."""
    text = (MISSIONS / "apartment" / "world.yaml").read_text()
    text = text.replace("map: apartment.vectormap.txt", f"map: {MISSIONS / 'apartment' / 'apartment.vectormap.txt'}")
    text = text[:text.index("target_sets:")] + "target_sets:\n  - [Hall Open Floor]\n"
    path = tmp_path_factory.mktemp("world") / "world.yaml"
    path.write_text(text)
    return path


@pytest.mark.parametrize("name,setting,live", [("lidar_cpp", "lidar_cpp", False), ("visual_cpp", "visual_cpp", False),
                                               ("live", "live", True), ("live_realloc", "live_realloc", True),
                                               ("live_short", "live", True)])
def test_shipped_mission_runs_to_its_end(tmp_path, name, setting, live):
    out = tmp_path / "run"
    result = run_mission(name, seed=1, out_dir=out, time_limit=12.0, plots=False, bag=False)
    assert result["end_reason"] in ("time_limit", "objects_confirmed")
    assert result["setting"] == setting and result["live"] is live and result["seed"] == 1
    assert set(result["robots"]) == {"a1", "hsr"}
    assert all(r["path_length_true_m"] > 0.5 for r in result["robots"].values())   # both robots drove their plans
    assert json.loads((out / "result.json").read_text())["setting"] == setting
    assert (out / "COMPLETE").exists()
    if not live:
        assert result["priority_waypoints_used"] == 0


@pytest.mark.slow
def test_live_finds_the_target_and_stops(tmp_path, easy_world):
    mission = _mission(tmp_path, "live", world=easy_world, name="easy")
    out = tmp_path / "run"
    result = run_mission(mission, seed=0, initial_condition=1, targets=1, out_dir=out, time_limit=200.0)
    assert result["success"] and result["end_reason"] == "objects_confirmed"
    assert result["end_time_s"] < 200.0
    assert [d["target"] for d in result["detections"]] == ["Hall Open Floor"]
    (track,) = [t for t in result["tracks"] if t["confirmed"]]       # the trial's one target: count 1
    assert track["true_positive"] and track["target"] == "Hall Open Floor" and result["false_positives"] == 0
    assert track["confirmed_at_s"] == pytest.approx(result["end_time_s"], abs=0.2)
    for f in ("result.json", "trajectory.png", "entropy.png", "COMPLETE"):
        assert (out / f).exists(), f
    assert any((out / "bag").glob("*.mcap"))


@pytest.mark.slow
def test_a_mission_ends_on_its_count_of_confirmed_objects(tmp_path):
    """Two targets placed, the mission asks for one: it ends on the first confirmed track, the other missed."""
    path = tmp_path / "one.yaml"
    path.write_text(yaml.safe_dump({"name": "one", "include": [str(MISSIONS / "live.yaml")], "objects": {"count": 1}}))
    result = run_mission(path, seed=1, time_limit=150.0, plots=False, bag=False)
    assert result["end_reason"] == "objects_confirmed" and result["end_time_s"] < 150.0
    confirmed = [t for t in result["tracks"] if t["confirmed"]]
    assert len(confirmed) == 1 and confirmed[0]["true_positive"]
    assert [t["found"] for t in result["targets"]].count(True) == 1 and not result["success"]


def test_fallen_robot_is_reported_and_survivor_replanned(tmp_path):
    mission = _mission(tmp_path, "live_realloc", {"a1": {"fall_hazard_per_m": 0.5}}, name="falls")
    result = run_mission(mission, seed=2, time_limit=40.0, plots=False, bag=False)
    failures = {f["robot"]: f["reason"] for f in result["robot_failures"]}
    assert failures == {"a1": "fell"}
    assert result["robots"]["a1"]["status"] == "failed" and result["robots"]["hsr"]["status"] != "failed"
    assert result["replans"] >= 1                                   # reallocation of a1's unfinished work
    assert result["robots"]["hsr"]["path_length_true_m"] > result["robots"]["a1"]["path_length_true_m"]


def test_team_failure_ends_the_mission_early(tmp_path):
    mission = _mission(tmp_path, "lidar_cpp", {"a1": {"fall_hazard_per_m": 2.0}, "hsr": {"freeze_at": 3.0}},
                       name="doomed")
    result = run_mission(mission, seed=0, time_limit=120.0, plots=False, bag=False)
    assert result["end_reason"] == "team_failed" and result["end_time_s"] < 30.0
    reasons = {f["robot"]: f["reason"] for f in result["robot_failures"]}
    assert reasons == {"a1": "fell", "hsr": "comms_lost"}
    assert not result["success"]
    assert result["failure_mode"] in ("A1 Locomotion Failure", "HSR Navigation Failure", "Path Failure")


def test_cli_run_is_reproducible_from_the_seed(tmp_path, capsys):
    out = tmp_path / "cli"
    status = cli_main(["run", "live", "--seed", "4", "--time-limit", "8", "--out", str(out), "--quiet",
                       "--robot", "hsr=sim"])
    printed = capsys.readouterr().out
    assert f"results written to {out}" in printed
    first = json.loads((out / "result.json").read_text())
    assert status == (0 if first["success"] else 1) and first["complete"] is True       # 8 s: not all found
    again = run_mission("live", seed=4, time_limit=8.0, plots=False, bag=False)
    assert again["robots"]["a1"]["path_length_true_m"] == first["robots"]["a1"]["path_length_true_m"]
    assert again["robots"]["hsr"]["path_length_true_m"] == first["robots"]["hsr"]["path_length_true_m"]


def test_cli_run_rejects_bad_initial_condition(capsys):
    assert cli_main(["run", "live", "--initial-condition", "7", "--quiet"]) == 2
    err = capsys.readouterr().err
    assert "initial condition 7 does not exist" in err and "Traceback" not in err


def test_status_view_lines_and_terminal_frames():
    import io

    from live_bt.executive.status_view import StatusView

    snap = {"mission": "live", "t": 12.5, "found": 1, "total": 2, "entropy": 1234.5,
            "events": [(2.0, "a1: priority waypoint for region R1"), (3.0, "hsr: reported failure: bumped")],
            "robots": [{"robot": "a1", "state": "inspecting", "node": "InspectRegion",
                        "path_length_estimated_m": 4.25, "waypoint": 3, "waypoints": 21, "priority": 1, "regions": 2,
                        "recoveries": 0, "failure": None}]}
    plain = io.StringIO()
    view = StatusView(plain, tty=False, line_period=30.0)
    view.update(snap)
    view.update(dict(snap, t=20.0))                  # within the line period: no second status line
    lines = plain.getvalue().splitlines()
    assert lines[0] == "[    3.0s] hsr: reported failure: bumped"          # routine region events left out
    assert lines[1].startswith("[   12.5s] targets 1/2  entropy 1234")
    assert "a1: inspecting path 4.2 m (est.)" in lines[1]
    assert len(lines) == 2 and "\x1b" not in plain.getvalue()
    term = io.StringIO()
    tty = StatusView(term, tty=True, redraw_period=0.0)
    tty.update(snap)
    tty.update(dict(snap, t=13.0))
    out = term.getvalue()
    assert "InspectRegion" in out and "3/21" in out and "targets found 1/2" in out and "region R1" in out
    assert "est. m" in out                           # the table says which path length it shows
    assert "\x1b[5F" in out                          # the second frame redraws over the first (5 lines)


def test_same_mission_on_another_plugin_with_an_override():
    result = run_mission("live", seed=0, overrides={"a1": "a1"}, time_limit=8.0, plots=False, bag=False)
    assert result["robots"]["a1"]["path_length_true_m"] > 0.5      # the A1 plugin (emulated CAN base) drove its plan
    assert result["robots"]["hsr"]["path_length_true_m"] > 0.5     # beside a simulated HSR
