"""The networked search server over real DDS (private namespace): a robot's RemoteServer against a ServerNode.

Round trips of plans, observations, region offers and failure reports; hostile peers are in
test_hostile_peers.py.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from live_bt.fov import camera_triangle, lidar_rectangle
from live_bt.geometry import Pose2D
from live_bt.robot import PoseEstimate
from live_bt.testing.ros_standins import wait_for

pytestmark = pytest.mark.ros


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
    # detections of a target of the run reach the server and come back in the status as a confirmed object
    from live_bt.detection import Detection

    name = rig.choice.targets[0]
    loc = rig.choice.world.targets[name]
    srv.config.heartbeat_timeout = 1e6           # a1 stays silent in this test
    rig.clock.advance(120.0)                     # time to drive there: the server checks the pose step
    view = Pose2D(loc.x - 1.0, loc.y, 0.0)
    sent = []
    for _ in range(6):                           # six frames sent in a burst, not awaited: one confirmed object
        rig.clock.advance(0.6)
        sent.append(rig.clock.now())
        remote.observe("hsr", PoseEstimate(view, rig.clock.now()), [], [],
                       [Detection("suitcase", loc.x, loc.y, rig.clock.now(), "hsr")])
    assert rig.pump(lambda: sum(t.detections for t in srv.object_tracks()) == 6)   # every step used
    (track,) = srv.object_tracks()
    assert (track.first_seen, track.last_seen) == (sent[0], sent[-1]), "each detection at its frame's stamp"
    assert rig.pump(lambda: len(remote.confirmed_objects()) == 1)
    (found,) = remote.confirmed_objects().values()
    assert found.robot == "hsr" and found.label == "suitcase" and not remote.done() and remote.objects_total == 2
    assert remote.track_decided(track.id) and not remote.track_decided("T999")   # from the status, as a look ends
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
    remote.release_region("hsr", offer.region_id, False, halted=True)    # a yield: open again, no attempt
    assert rig.pump(lambda: srv.regions()[0].state == "open")
    assert srv.regions()[0].attempts == 0 and srv.regions()[0].claimed_by is None
    offer = None
    assert rig.pump(offered)
    remote.release_region("hsr", offer.region_id, True)
    assert rig.pump(lambda: srv.regions()[0].state == "inspected")


