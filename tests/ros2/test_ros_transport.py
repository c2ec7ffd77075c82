"""The networked search server over real DDS (private namespace): a robot's RemoteServer against a ServerNode.

Round trips of plans, observations, region offers and failure reports, and hostile input: every bad
message is dropped and counted by reason while the server keeps its state and keeps serving.
"""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from live_bt.clock import SimClock
from live_bt.fov import FoV, camera_triangle, lidar_rectangle
from live_bt.geometry import Pose2D
from live_bt.robot import PoseEstimate
from live_bt.testing.ros_standins import need_private_dds, wait_for

pytestmark = pytest.mark.ros


class Rig:
    def __init__(self, choice, template):
        import copy

        from live_bt.executive.assembly import local_search_map
        from live_bt.ros2.remote_server import RemoteServer
        from live_bt.ros2.ros_node import RosNode
        from live_bt.ros2.server_node import ServerNode

        self.choice = choice
        self.server = copy.deepcopy(template)    # planning takes seconds: done once per module
        self.clock = self.server.clock
        self.sros = RosNode("search_server")
        self.node = ServerNode(self.server, self.sros)
        self.sros.start()
        self.rros = RosNode("robot_hsr")
        grid, sm = local_search_map(self.choice)
        self.remote = RemoteServer(self.rros, "hsr", ["a1", "hsr"], grid, sm, self.clock, choice.mission.setting)
        self.rros.start()
        pubs = [self.remote._pose_pub, self.remote._fov_pub, self.remote._regions_pub, self.remote._det_pub,
                self.remote._req_pub]
        assert wait_for(lambda: all(p.get_subscription_count() > 0 for p in pubs), 10.0), "discovery"

    def pump(self, cond, timeout=8.0) -> bool:
        def step():
            with self.sros.lock:
                self.node.periodic()
            return cond()
        return wait_for(step, timeout, 0.02)

    def snapshot(self):
        s = self.server
        return (s.entropy(), dict(s.found_targets()), {n: (r.pose, r.failed) for n, r in s.robots.items()},
                {n: s.plan_version(n) for n in s.robots}, len(s.regions()), s.search_map.prob.copy())

    def close(self):
        self.rros.close()
        self.sros.close()


@pytest.fixture(scope="module")
def template():
    need_private_dds()
    from live_bt.executive.assembly import build_server, choose_run

    choice = choose_run("live_short", initial_condition=1, targets=0)
    server = build_server(choice, SimClock())
    server.initial_plans()
    return choice, server


@pytest.fixture
def rig(template):
    r = Rig(*template)
    yield r
    r.close()


def _same_poses(a, b) -> bool:
    return len(a) == len(b) and all(math.hypot(p.x - q.x, p.y - q.y) < 1e-9 for p, q in zip(a, b))


def test_plans_observations_detections_and_failures_round_trip(rig):
    srv, remote = rig.server, rig.remote
    assert rig.pump(lambda: remote.plan_version("hsr") == 1)
    assert _same_poses(remote.plan_for("hsr").waypoints, srv.plan_for("hsr").waypoints)
    start = srv.robots["hsr"].spec.start
    pose = Pose2D(start.x + 0.5, start.y, 0.3)
    fovs = [lidar_rectangle(pose, 4.0, 4.0), camera_triangle(pose, math.radians(58), 4.0)]
    h0 = srv.entropy()
    rig.clock.advance(1.0)
    remote.observe("hsr", PoseEstimate(pose, 1.0), fovs, [], [])
    assert rig.pump(lambda: srv.robots["hsr"].pose == pose and srv.entropy() < h0)
    assert srv.robots["hsr"].last_heard == 1.0, "a pose is the heartbeat"
    assert remote.camera_seen(np.array([[pose.x + 1.0, pose.y + 0.3]]))[0], "own camera-seen layer"
    # a teammate's FoV reaches this robot's own seen layers too
    from live_bt.ros2.convert import fov_markers

    a1_start = srv.robots["a1"].spec.start
    mate_pub = rig.sros.node.create_publisher(type(fov_markers([], 0.0)), "/a1/fov", 10)
    probe = np.array([[a1_start.x + 0.3, a1_start.y + 0.3]])
    assert not remote.search_map.lidar_seen_at(probe)[0]
    assert wait_for(lambda: (mate_pub.publish(fov_markers([lidar_rectangle(a1_start, 2.0, 2.0)], 1.0)),
                             remote.search_map.lidar_seen_at(probe)[0])[1], 8.0, 0.1)
    # a detection of a target of the run reaches the server and comes back in the status
    from live_bt.detection import Detection

    name = rig.choice.targets[0]
    loc = rig.choice.world.targets[name]
    remote.observe("hsr", None, [], [], [Detection(name, loc.x, loc.y, 1.0, "hsr")])
    assert rig.pump(lambda: name in remote.found_targets())
    assert remote.found_targets()[name].robot == "hsr" and not remote.done() and remote.targets_total == 2
    # a failure report takes the robot out; a replan request bumps the other robot's plan
    remote.report_failure("hsr", "bumped")
    assert rig.pump(lambda: "hsr" not in remote.healthy_robots())
    assert srv.failures[0][:2] == ("hsr", "bumped") and remote.failed_robots()["hsr"] == "bumped"
    remote.request_replan(["a1"])
    assert rig.pump(lambda: srv.plan_version("a1") == 2)


def test_region_offer_claim_and_release(rig):
    from live_bt.ros2.convert import RegionReport

    srv, remote = rig.server, rig.remote
    start = srv.robots["hsr"].spec.start
    # an STF region where an unmapped object stands (a candidate target location near the HSR)
    loc = rig.choice.world.targets["Kitchen Island"]
    region = RegionReport("hsr:1", loc.x, loc.y, support=5, first_seen=0.0, last_seen=0.0)
    remote.observe("hsr", PoseEstimate(start, 0.0), [], [region], [])
    assert rig.pump(lambda: len(srv.regions()) == 1)
    assert rig.pump(lambda: len(remote.regions()) == 1), "team regions come back on /inspection_regions"
    offer = None

    def offered():
        nonlocal offer
        offer = offer or remote.offer_region("hsr", start)
        return offer is not None
    assert rig.pump(offered)
    team_region = srv.regions()[0]
    assert offer.region_id == team_region.id and team_region.claimed_by == "hsr"
    assert math.isfinite(offer.pose.x) and srv.navgrid.is_free((offer.pose.x, offer.pose.y))
    remote.release_region("hsr", offer.region_id, True)
    assert rig.pump(lambda: srv.regions()[0].state == "inspected")


def _hostile_node():
    from geometry_msgs.msg import PoseStamped
    from std_msgs.msg import String
    from visualization_msgs.msg import MarkerArray

    from live_bt.ros2.ros_node import RosNode

    ros = RosNode("intruder")
    n = ros.node
    pubs = {"pose": n.create_publisher(PoseStamped, "/hsr/pose", 1000),
            "fov": n.create_publisher(MarkerArray, "/hsr/fov", 10),
            "intruder": n.create_publisher(PoseStamped, "/intruder/pose", 10),
            "det": n.create_publisher(MarkerArray, "/detections", 10),
            "req": n.create_publisher(String, "/search_server/request", 100),
            "regions": n.create_publisher(MarkerArray, "/hsr/inspection_regions", 10)}
    return ros, pubs, String


def test_hostile_messages_are_dropped_counted_and_change_nothing(rig):
    from live_bt.detection import Detection
    from live_bt.ros2.convert import RegionReport, detection_markers, fov_markers, pose_stamped, region_markers

    srv, node = rig.server, rig.node
    ros, pubs, String = _hostile_node()
    try:
        assert wait_for(lambda: all(p.get_subscription_count() > 0 for k, p in pubs.items() if k != "intruder"), 10)
        before = rig.snapshot()
        x0, y0 = srv.grid.origin.x, srv.grid.origin.y
        inside = Pose2D(x0 + 5.0, y0 + 5.0, 0.0)
        nan_pose = pose_stamped(inside, 0.0)
        nan_pose.pose.position.y = float("nan")
        pubs["pose"].publish(nan_pose)                                               # malformed (NaN)
        pubs["pose"].publish(pose_stamped(Pose2D(x0 - 50.0, y0, 0.0), 0.0))          # outside the map
        pubs["pose"].publish(pose_stamped(inside, 0.0, frame_id="odom"))             # wrong frame
        huge = FoV("lidar", (inside.x, inside.y), np.array([[0, 0], [500, 0], [500, 500], [0, 500]]) + 1.0, 800.0)
        pubs["fov"].publish(fov_markers([huge], 0.0))                                # absurd FoV
        flat = FoV("camera", (inside.x, inside.y), np.array([[inside.x, inside.y]] * 3), 4.0)
        pubs["fov"].publish(fov_markers([flat], 0.0))                                # zero-area FoV
        name = rig.choice.targets[0]
        loc = rig.choice.world.targets[name]
        pubs["det"].publish(detection_markers([Detection(name, loc.x, loc.y, 0.0, "mallory")]))  # unknown robot
        pubs["regions"].publish(region_markers([RegionReport("x", float("inf"), 1.0)], 0.0))     # malformed (inf)
        for text in ("{not json", json.dumps([1, 2]), json.dumps({"robot": "mallory", "op": "report_failure",
                                                                  "reason": "bumped"}),
                     json.dumps({"robot": "a1", "op": "format_disk"}),
                     json.dumps({"robot": "a1", "op": "report_failure", "reason": "bored"}),
                     json.dumps({"robot": "a1", "op": "offer_region", "seq": 1, "pose": [1e9, 0, 0]}),
                     "x" * 10_000):
            pubs["req"].publish(String(data=text))
        pubs["intruder"].publish(pose_stamped(inside, 0.0))
        expected = {"malformed": 5, "outside_map": 2, "absurd_fov": 2, "unknown_robot": 3,
                    "bad_request": 2, "too_large": 1}
        assert rig.pump(lambda: all(node.gate.dropped[k] >= v for k, v in expected.items()), 15), \
            (dict(node.gate.dropped), node.unknown_publishers)
        assert {k: node.gate.dropped[k] for k in expected} == expected
        assert "intruder" in node.unknown_publishers
        # a flood of well-formed poses: the bucket lets the burst through and drops the rest
        # (sustained, ~300 messages/s for 1.5 s: a burst alone mostly ends in the DDS reader queue's depth)
        import time

        for _ in range(450):
            pubs["pose"].publish(pose_stamped(srv.robots["hsr"].pose, 0.0))
            time.sleep(1 / 300)
        assert rig.pump(lambda: node.gate.dropped["flood"] > 0, 10)
        accepted_poses = node.gate.accepted["pose"]
        assert accepted_poses + node.gate.dropped["flood"] <= 450 and accepted_poses <= 100 + 50 * 5
        after = rig.snapshot()
        assert after[0] == before[0] and after[1] == before[1] and after[3] == before[3] and after[4] == before[4]
        assert np.array_equal(after[5], before[5]) and after[2]["a1"] == before[2]["a1"]
        assert not srv.failures and srv.robots["hsr"].pose.distance_to(before[2]["hsr"][0]) < 1e-9
        # ... and the server still serves: a good FoV from the real robot is applied
        pose = srv.robots["hsr"].spec.start
        rig.remote.observe("hsr", None, [lidar_rectangle(pose, 4.0, 4.0)], [], [])
        assert rig.pump(lambda: srv.entropy() < before[0])
        assert rig.pump(lambda: rig.remote.status().get("dropped", {}).get("too_large") == 1), \
            "the drop counters are in the server's status"
    finally:
        ros.close()
