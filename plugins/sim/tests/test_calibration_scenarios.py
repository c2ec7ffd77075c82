"""The simulator's calibration scenarios load, stay apart from the bench worlds, and drive as the docs say."""

from __future__ import annotations

from pathlib import Path

from live_bt_sim.calibration import FLOOR, HERE, OBJECTS, drive, lane_goals, robot

from live_bt.geometry import Pose2D
from live_bt.mission.loader import load_mission
from live_bt.world.difficulty import suite_world_paths
from live_bt.world.loader import load_world

ROOT = Path(__file__).resolve().parents[3]


def test_every_calibration_world_loads_and_none_is_a_bench_world():
    worlds = sorted(HERE.glob("*.yaml"))
    assert {FLOOR, OBJECTS} <= set(worlds) and len(worlds) >= 3
    names = {load_world(p).name for p in worlds}
    bench = {load_world(shipped).name for shipped in [ROOT / "missions/apartment/world.yaml"]}
    bench |= {p.parent.name for p in suite_world_paths()}
    assert not names & bench


def test_calibration_missions_run_on_the_slot_world():
    for name in ("live_slots", "visual_slots"):
        m = load_mission(ROOT / "benchmarks" / "calibration_missions" / f"{name}.yaml",   # the world is the sim's
                         roots=(ROOT / "plugins" / "sim" / "live_bt_sim" / "calibration",))
        assert m.world.name == "calibration_slots"


def test_hsr_sweeps_one_room_of_lanes_ending_near_walls_without_contact():
    r, sim, clock = robot(load_world(FLOOR), "hsr", 0, Pose2D(1.0, 7.0, 0.0))
    out = drive(r, sim, clock, lane_goals([0]))
    assert not out["bumped"] and out["outcomes"]["succeeded"] >= 10 and out["distance"] > 20.0
