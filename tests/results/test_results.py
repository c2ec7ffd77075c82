"""Run outputs: result.json, failure-mode rules, plots, and the MCAP bag read back by an independent reader.

The bag is written with ``rosbags``; here it is read with the ``mcap`` package and a hand-written CDR
decoder, so the two implementations check each other.
"""

from __future__ import annotations

import hashlib
import json
import math
import struct
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pytest
from mcap.reader import make_reader

import live_bt
from live_bt.detection import Detection
from live_bt.geometry import Pose2D
from live_bt.maps.vectormap import VectorMap
from live_bt.results import failure_modes as fm
from live_bt.results.atomic import is_complete
from live_bt.results.record_docs import FIELDS, documented_keys
from live_bt.results.result_record import RESULT_KEYS, build_result
from live_bt.results.run_dir import event_line
from live_bt.results.run_log import RunLog
from live_bt.results.writer import write_run
from live_bt.scan import LaserScan, beam_angles
from live_bt.team.object_tracks import ObjectTracks

REPO = Path(__file__).resolve().parents[2]


class Cdr:
    """Minimal little-endian CDR reader (alignment relative to the end of the 4-byte encapsulation)."""

    def __init__(self, data: bytes):
        assert data[:2] == b"\x00\x01", "expected CDR little endian"
        self.buf, self.pos = memoryview(data)[4:], 0

    def _align(self, n):
        self.pos += (-self.pos) % n

    def _unpack(self, fmt, size):
        self._align(size)
        (v,) = struct.unpack_from("<" + fmt, self.buf, self.pos)
        self.pos += size
        return v

    def i32(self):
        return self._unpack("i", 4)

    def u32(self):
        return self._unpack("I", 4)

    def f32(self):
        return self._unpack("f", 4)

    def f64(self):
        return self._unpack("d", 8)

    def string(self):
        n = self.u32()
        s = bytes(self.buf[self.pos:self.pos + n - 1]).decode()
        self.pos += n
        return s

    def array(self, dtype, size):
        n = self.u32()
        if size > 1 and n:
            self._align(size)
        a = np.frombuffer(self.buf, dtype=dtype, count=n, offset=self.pos).copy()
        self.pos += n * size
        return a

    def header(self):
        sec, nsec = self.i32(), self.u32()
        return sec + nsec * 1e-9, self.string()

    def pose(self):
        return [self.f64() for _ in range(7)]


def read_bag(bag_dir):
    files = list(bag_dir.glob("*.mcap"))
    assert len(files) == 1
    out = {}
    with open(files[0], "rb") as fh:
        for schema, channel, message in make_reader(fh).iter_messages():
            out.setdefault(channel.topic, []).append((schema.name, message.log_time, message.data))
    return out


@dataclass
class Target:
    name: str
    x: float
    y: float
    yaw: float = 0.0
    difficulty: str = "medium"


def confirmed_tracks(first: Detection) -> ObjectTracks:
    """``first`` and five more frames of the same object over 2.5 s: one confirmed track."""
    tracks = ObjectTracks(object_density=0.02)
    for k in range(6):
        tracks.add(first if k == 0 else Detection(first.label, first.x, first.y, first.stamp + 0.5 * k, first.robot))
    return tracks


class World:
    name = "box"
    map_path = "box.vectormap.txt"
    map = VectorMap(np.array([(0, 0, 6, 0), (6, 0, 6, 4), (6, 4, 0, 4), (0, 4, 0, 0)], float), "box")
    targets = {"t1": Target("t1", 5.0, 3.0), "t2": Target("t2", 1.0, 3.5, difficulty="hard")}
    clutter = []
    initial_conditions = [{"a1": Pose2D(1, 1, 0)}]


@dataclass
class Plan:
    waypoints: list
    path: np.ndarray
    length: float


def sample_log():
    log = RunLog(World(), scan_period=0.5, map_period=1.0)
    a_min, inc = beam_angles(math.radians(270), 181)
    for i in range(41):
        t = 0.1 * i
        truth = Pose2D(1 + 0.1 * i, 1.0, 0.0)
        log.pose("a1", t, Pose2D(truth.x + 0.02, truth.y, 0.01), truth)
        log.scan("a1", t, LaserScan(a_min, inc, 0.05, 20.0, np.full(181, 2.0 + 0.01 * i), stamp=t))
        log.search_map(t, np.full((40, 60), -1, np.int8), 0.1, Pose2D(0, 0, 0))
        log.entropy(t, 100.0 - i)
    log.plan("a1", 0.0, Plan([Pose2D(5, 1, 0)], np.array([[1, 1], [3, 1], [5, 1.0]]), 4.0))
    log.regions(1.0, [{"id": "R1", "x": 5.0, "y": 3.0, "support": 4, "state": "open"}])
    log.regions(1.5, [{"id": "R1", "x": 5.0, "y": 3.0, "support": 4, "state": "open"}])  # unchanged: dropped
    log.regions(2.0, [{"id": "R1", "x": 5.0, "y": 3.0, "support": 4, "state": "claimed"}])
    log.priority_waypoint("a1", 2.0, "R1", Pose2D(4.0, 2.0, 0.8))
    det = Detection("suitcase", 5.05, 2.95, 3.25, "a1", robot_pose=Pose2D(4.0, 2.0, 0.8))
    log.detection(det)
    log.robot_status("a1", 4.0, "succeeded")
    return log, det


def test_run_log_throttles_and_measures():
    log, _ = sample_log()
    tr = log.robots["a1"]
    assert len(tr.poses) == 41
    assert [t for t, _ in tr.scans] == pytest.approx([0.0, 0.5, 1.0, 1.5, 2.0, 2.5, 3.0, 3.5, 4.0])
    assert [m.t for m in log.maps] == pytest.approx([0.0, 1.0, 2.0, 3.0, 4.0])
    assert len(log.region_snapshots) == 2
    assert log.path_length("a1") == pytest.approx(4.0)           # truth
    assert log.path_length("a1", truth=False) == pytest.approx(4.0, abs=0.05)
    assert log.active_time("a1") == pytest.approx(4.0)
    # a callable snapshot is only built when kept
    built = []

    def snapshot():
        built.append(1)
        return np.zeros((40, 60), np.int8)

    assert not log.search_map(4.5, snapshot, 0.1, Pose2D(0, 0, 0)) and built == []
    assert log.search_map(5.0, snapshot, 0.1, Pose2D(0, 0, 0)) and built == [1]


def test_write_run_writes_everything_and_marks_complete(tmp_path):
    log, det = sample_log()

    class Server:
        class config:
            setting, live, reallocate_on_failure, object_class = "lidar_cpp", True, False, "suitcase"
        robots = {"a1": None}
        failures = []
        replans = []
        tracks = confirmed_tracks(det)

        def object_tracks(self):
            return self.tracks.tracks()

    result = build_result(setting="live", seed=3, world=World(), initial_condition=1, target_set=2,
                          targets=["t1", "t2"], run_log=log, server=Server(), kinds={"a1": "a1"},
                          visibility={"t2": [{"robot": "a1", "t": 2.0, "detected": False}]},
                          end_time=4.0, end_reason="time_limit")
    out = write_run(tmp_path / "run", log, result)
    assert is_complete(out)
    data = json.loads((out / "result.json").read_text())
    for key in RESULT_KEYS:
        assert key in data
    assert data["setting"] == "live" and data["planner"] == "lidar_cpp" and data["live"] is True
    assert data["seed"] == 3 and data["world"] == "box" and data["initial_condition"] == 1
    assert data["initial_condition_name"] == "IC1" and (data["target_set"], data["target_set_name"]) == (2, "TS2")
    assert data["start_poses"] == {"a1": {"x_m": 1.0, "y_m": 1.0, "yaw_rad": 0.0}}
    assert data["targets"] == [{"name": "t1", "difficulty": "medium", "found": True},
                               {"name": "t2", "difficulty": "hard", "found": False}]
    assert data["success"] is False and data["failure_mode"] == fm.OBJECT_DETECTION_FAILURE
    a1 = data["robots"]["a1"]
    assert a1["path_length_true_m"] == 4.0 and a1["active_time_s"] == 4.0
    assert a1["path_length_estimated_m"] == pytest.approx(4.0, abs=0.05)
    assert data["path_length_total_true_m"] == 4.0 and data["end_time_s"] == 4.0
    assert (data["entropy_initial_nats"], data["entropy_final_nats"], data["entropy_final_fraction"]) == (
        100.0, 60.0, 0.6)
    assert data["detections"] == [{"target": "t1", "label": "suitcase", "robot": "a1", "time_s": 3.25,
                                   "position": {"x_m": 5.05, "y_m": 2.95},
                                   "robot_pose": {"x_m": 4.0, "y_m": 2.0, "yaw_rad": 0.8}, "confidence": 1.0}]
    (track,) = data["tracks"]
    (confirmed,) = Server.tracks.confirmed()              # the hit that took its score over the threshold
    assert confirmed.confirmed_at in {det.stamp + 0.5 * k for k in range(1, 6)}
    assert track["target"] == "t1" and track["true_positive"] and track["confirmed_at_s"] == confirmed.confirmed_at
    assert data["false_positives"] == 0 and data["true_positive_radius_m"] == 1.5
    # lengths to the mm, times to the ms: 0.1 m steps summed in floating point print as 4.0, not 3.9999999999999996
    assert all(len(repr(v).split(".")[-1]) <= 3 for v in (a1["path_length_estimated_m"], data["end_time_s"]))
    assert data["priority_waypoints"][0]["region_id"] == "R1" and data["priority_waypoints_used"] == 1
    for name in ("trajectory.png", "entropy.png"):
        assert (out / name).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert (out / "bag" / "metadata.yaml").is_file()
    assert not [p for p in out.rglob("*") if p.name.startswith(".")]  # no temporaries


def test_bag_read_back_with_an_independent_reader(tmp_path):
    log, det = sample_log()
    out = write_run(tmp_path / "run", log, {"setting": "x"}, plots=False)
    topics = read_bag(out / "bag")
    assert set(topics) == {"/a1/pose", "/a1/scan", "/a1/global_plan", "/search_map", "/inspection_regions",
                           "/detections", "/detection_markers", "/a1/priority_waypoint", "/map", "/entropy", "/tf",
                           "/tf_static", "/clock"}   # the display topics: tests/ros2/test_bag_display.py
    schema, t_ns, raw = topics["/a1/pose"][10]
    assert schema == "geometry_msgs/msg/PoseStamped" and t_ns == 1_000_000_000
    c = Cdr(raw)
    stamp, frame = c.header()
    x, y, z, qx, qy, qz, qw = c.pose()
    assert stamp == pytest.approx(1.0) and frame == "map"
    assert (x, y) == pytest.approx((2.02, 1.0)) and 2 * math.atan2(qz, qw) == pytest.approx(0.01)
    assert len(topics["/a1/pose"]) == 41

    schema, _, raw = topics["/a1/scan"][2]
    assert schema == "sensor_msgs/msg/LaserScan"
    c = Cdr(raw)
    stamp, frame = c.header()
    a_min, a_max, a_inc, _, _, r_min, r_max = (c.f32() for _ in range(7))
    ranges = c.array(np.float32, 4)
    assert stamp == pytest.approx(1.0) and frame == "a1/laser"
    assert a_min == pytest.approx(-math.radians(135)) and a_max == pytest.approx(math.radians(135), abs=1e-5)
    assert len(ranges) == 181 and ranges[0] == pytest.approx(2.10) and r_max == pytest.approx(20.0)

    schema, _, raw = topics["/search_map"][0]
    assert schema == "nav_msgs/msg/OccupancyGrid"
    c = Cdr(raw)
    c.header()
    c.i32(), c.u32()
    res, w, h = c.f32(), c.u32(), c.u32()
    c.pose()
    data = c.array(np.int8, 1)
    assert (res, w, h) == (pytest.approx(0.1), 60, 40) and len(data) == 2400 and (data == -1).all()

    schema, _, raw = topics["/a1/global_plan"][0]
    assert schema == "nav_msgs/msg/Path"
    c = Cdr(raw)
    c.header()
    n = c.u32()
    pts = []
    for _ in range(n):
        c.header()
        pts.append(c.pose()[:2])
    assert np.allclose(pts, [[1, 1], [3, 1], [5, 1]])

    schema, _, raw = topics["/detections"][0]
    assert schema == "vision_msgs/msg/Detection3DArray"
    c = Cdr(raw)
    assert c.header() == (pytest.approx(3.25), "map") and c.u32() == 1
    assert c.header() == (pytest.approx(3.25), "map") and c.u32() == 1      # one Detection3D, one hypothesis
    label, score = c.string(), c.f64()
    px, py = c.pose()[:2]
    cov = [c.f64() for _ in range(36)]
    assert (label, score) == ("suitcase", 1.0) and (px, py) == pytest.approx((5.05, 2.95))
    assert cov[0] == -1.0                               # position_std unknown
    assert c.pose()[:2] == pytest.approx((5.05, 2.95)) and [c.f64() for _ in range(3)] == [0.0, 0.0, 0.0]
    assert json.loads(c.string()) == {"robot": "a1", "robot_pose": [4.0, 2.0, 0.8]}

    schema, _, raw = topics["/detection_markers"][0]
    assert schema == "visualization_msgs/msg/MarkerArray"
    c = Cdr(raw)
    assert c.u32() == 2                                 # the label first, then the cylinder
    stamp, frame = c.header()
    ns, mid, mtype, action = c.string(), c.i32(), c.i32(), c.i32()
    px, py = c.pose()[:2]
    assert stamp == pytest.approx(3.25) and ns == "suitcase" and mtype == 9 and mid == 0 and action == 0
    assert (px, py) == pytest.approx((5.05, 2.95))
    assert len(topics["/inspection_regions"]) == 2


def test_failure_mode_rules():
    targets = ["a", "b"]
    ok = fm.classify_failure(targets, ["a", "b"])
    assert ok["success"] and ok["failure_mode"] is None
    # plans followed, a target never in any camera: Path Failure
    assert fm.classify_failure(targets, ["a"])["failure_mode"] == fm.PATH_FAILURE
    # in the camera, not detected: Object Detection Failure
    vis = [{"target": "b", "robot": "hsr", "t": 5.0, "detected": False}]
    assert fm.classify_failure(targets, ["a"], visibility=vis)["failure_mode"] == fm.OBJECT_DETECTION_FAILURE
    # a detected frame of a found target does not count
    vis_found = {"a": [{"detected": False}], "b": []}
    assert fm.classify_failure(targets, ["a"], visibility=vis_found)["failure_mode"] == fm.PATH_FAILURE
    # robot failures end the trial: the earliest decides
    fails = [{"robot": "a1", "reason": "fell", "t": 9.0}, {"robot": "hsr", "reason": "bumped", "t": 3.0}]
    r = fm.classify_failure(targets, ["a"], fails, visibility=vis)
    assert r["failure_mode"] == fm.HSR_NAVIGATION_FAILURE
    assert r["robot_failures"] == [fm.HSR_NAVIGATION_FAILURE, fm.A1_LOCOMOTION_FAILURE]
    # with reallocation the survivors' miss is blamed on detection first
    r = fm.classify_failure(targets, ["a"], fails, visibility=vis, reallocated=True)
    assert r["failure_mode"] == fm.OBJECT_DETECTION_FAILURE
    assert fm.classify_failure(targets, ["a"], fails, reallocated=True)["failure_mode"] == fm.HSR_NAVIGATION_FAILURE
    # ... and when the survivors finished the replanned coverage and still missed it, on the path
    assert fm.classify_failure(targets, ["a"], fails, reallocated=True,
                               coverage_complete=True)["failure_mode"] == fm.PATH_FAILURE
    # a success stays a success even if a robot failed (the other one found everything)
    assert fm.classify_failure(targets, ["a", "b"], fails)["success"]
    # other terminal reasons by robot kind
    assert fm.robot_failure_mode("stuck", "a1") == fm.A1_LOCOMOTION_FAILURE
    assert fm.robot_failure_mode("comms_lost", "hsr") == fm.HSR_NAVIGATION_FAILURE


def test_build_result_reads_the_simulator_truth():
    """Path length from the simulator's true distance; Object Detection Failure from its frame records."""
    log, det = sample_log()

    @dataclass
    class Frame:
        stamp: float
        robot: str
        target: str
        detected: bool

    class Truth:
        frames = [Frame(1.0, "a1", "t1", True), Frame(2.0, "a1", "t2", False)]

        def distance(self, name):
            return {"a1": 4.25}[name]

    class Server:
        class config:
            object_class = "suitcase"
        robots = {"a1": None}
        failures = [("a1", "bumped", 3.5)]
        replans = []
        tracks = confirmed_tracks(det)

        def object_tracks(self):
            return self.tracks.tracks()

    r = build_result(setting="lidar_cpp", seed=0, world=World(), initial_condition=1, target_set=1,
                     targets=["t1", "t2"], run_log=log, server=Server(), truth=Truth(), kinds={"a1": "hsr"})
    assert r["robots"]["a1"]["path_length_true_m"] == 4.25
    assert r["robot_failures"] == [{"robot": "a1", "reason": "bumped", "time_s": 3.5, "kind": "hsr"}]
    assert r["seen_undetected"] == ["t2"]
    # the bump ended the trial before anyone could re-look: the robot failure is the mode
    assert r["failure_mode"] == fm.HSR_NAVIGATION_FAILURE and r["robots"]["a1"]["failure"] == "bumped"
    Truth.frames = [Frame(1.0, "a1", "t1", True)]
    Server.failures = []
    r = build_result(setting="lidar_cpp", seed=0, world=World(), initial_condition=1, target_set=1,
                     targets=["t1", "t2"], run_log=log, server=Server(), truth=Truth())
    assert r["failure_mode"] == fm.PATH_FAILURE and r["missed"] == ["t2"]


def test_a_short_mission_writes_a_complete_run_dir(tmp_path):
    """The runner's run directory end to end: result.json keys (each documented), provenance, the events as
    printed, plots, and a bag with every robot topic."""
    from live_bt.executive.mission_run import run_mission

    result = run_mission("live", seed=1, initial_condition=2, targets=3, out_dir=tmp_path / "run", time_limit=15)
    out = tmp_path / "run"
    assert is_complete(out)
    data = json.loads((out / "result.json").read_text())
    assert data["setting"] == "live" and data["seed"] == 1 and data["world"] == "apartment"
    for key in ("success", "failure_mode", "path_length_total_true_m", "targets", "end_reason"):
        assert data[key] == result[key]          # the file holds what run_mission returned
    assert set(data["robots"]) == {"a1", "hsr"} and data["path_length_total_true_m"] > 0
    # the paper's numbering: --initial-condition 2 is the world's second, named IC2
    assert (data["initial_condition"], data["initial_condition_name"], data["target_set"]) == (2, "IC2", 3)
    assert [t["name"] for t in data["targets"]] == ["Bathroom Tub", "Behind Couch"]
    # files named relative to the repo (the map relative to its world file), never by absolute path
    mission, world = REPO / data["mission_file"], REPO / data["world_file"]
    assert mission.name == "live.yaml" and world.name == "world.yaml" and data["map_file"] == "apartment.vectormap.txt"
    assert (world.parent / data["map_file"]).is_file() and not Path(data["mission_file"]).is_absolute()
    assert data["mission_sha256"] == hashlib.sha256(mission.read_bytes()).hexdigest()
    assert data["live_bt_version"] == live_bt.__version__ and data["command"]
    assert documented_keys(data) <= {key for key, _ in FIELDS} | {"mission", "ticks"}
    events = [json.loads(line) for line in (out / "events.jsonl").read_text().splitlines()]
    assert (out / "events.log").read_text().splitlines() == [event_line(e["t"], e["event"]) for e in events]
    assert events and events[-1]["event"].startswith("mission ended")
    topics = read_bag(out / "bag")
    for robot in ("a1", "hsr"):
        assert {f"/{robot}/pose", f"/{robot}/scan", f"/{robot}/global_plan"} <= set(topics)
    assert "/search_map" in topics
    # the plan in the bag is the plan the server handed out: a path starting at the robot
    c = Cdr(topics["/a1/global_plan"][0][2])
    c.header()
    assert c.u32() > 1
    c.header()
    x, y = c.pose()[:2]
    assert math.hypot(x - data["start_poses"]["a1"]["x_m"], y - data["start_poses"]["a1"]["y_m"]) < 0.5
