"""The central search server: plans, search map, region registry and claims, detections, failures."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import pytest

from live_bt.clock import SimClock
from live_bt.coverage import RobotSpec
from live_bt.detection import Detection
from live_bt.errors import InputError
from live_bt.fov import camera_triangle, lidar_rectangle
from live_bt.geometry import Pose2D
from live_bt.maps.convert import rasterize
from live_bt.maps.vectormap import VectorMap
from live_bt.robot import FailureReason, PoseEstimate
from live_bt.team.port import PriorityWaypoint
from live_bt.team.region_registry import CLAIMED, INSPECTED, NO_VIEWPOINT, OPEN, RegionRegistry
from live_bt.team.search_server import SearchServer, ServerConfig
from live_bt.testing.fakes import FakeRegion


@dataclass
class Target:
    name: str
    x: float
    y: float
    yaw: float = 0.0
    difficulty: str = "easy"


class FakeWorld:
    """Two rooms 6 x 5 m side by side, joined by a 1.2 m door; two targets."""

    name = "two_rooms"

    def __init__(self):
        segs = [(0, 0, 12, 0), (12, 0, 12, 5), (12, 5, 0, 5), (0, 5, 0, 0),
                (6, 0, 6, 1.9), (6, 3.1, 6, 5)]
        self.map = VectorMap(np.array(segs, dtype=float), "two_rooms")
        self.targets = {"left": Target("left", 2.0, 4.5), "right": Target("right", 10.5, 0.6, difficulty="hard"),
                        "spare": Target("spare", 9.0, 4.5)}
        self.initial_conditions = [{"a1": Pose2D(1, 1, 0), "hsr": Pose2D(11, 4, math.pi)}]

    def static_grid(self, resolution):
        return rasterize(self.map, resolution)


def make_server(realloc=False, live=True, setting="lidar_cpp", timeout=5.0, verify_claims=3):
    world = FakeWorld()
    clock = SimClock()
    team = [RobotSpec("a1", Pose2D(1, 1, 0), 0.5, 0.25), RobotSpec("hsr", Pose2D(11, 4, math.pi), 0.3, 0.25)]
    cfg = ServerConfig(setting=setting, live=live, reallocate_on_failure=realloc, heartbeat_timeout=timeout,
                       object_count=2, verify_claims=verify_claims)
    return SearchServer(world, team, cfg, clock), clock


def est(x, y, yaw=0.0, t=0.0):
    return PoseEstimate(Pose2D(x, y, yaw), t)


def test_initial_plans_one_per_robot_and_versions_bump():
    server, _ = make_server()
    assert server.plan_version("a1") == 0
    plans = server.initial_plans()
    assert set(plans) == {"a1", "hsr"}
    for name, plan in plans.items():
        assert len(plan.waypoints) > 0 and plan.length > 0
        assert server.plan_for(name) is plan
        assert server.plan_version(name) == 1
    server.initial_plans()  # idempotent
    assert server.plan_version("a1") == 1
    with pytest.raises(KeyError, match="unknown robot 'ghost'"):
        server.plan_for("ghost")


def test_observe_updates_search_map_and_entropy():
    server, _ = make_server()
    h0 = server.entropy()
    pose = Pose2D(1.0, 2.5, 0.0)
    server.observe("a1", est(1, 2.5), [camera_triangle(pose, math.radians(60), 3.0)], [], [])
    assert server.entropy() < h0
    assert server.camera_seen(np.array([[2.5, 2.5]]))[0]
    assert not server.camera_seen(np.array([[9.0, 2.5]]))[0]  # other room, never looked at
    server.observe("a1", est(1, 2.5), [lidar_rectangle(pose, 2.0, 2.0)], [], [])
    assert server.search_map.lidar_seen.any()


def test_claimed_region_not_offered_to_another_robot():
    server, _ = make_server()
    server.observe("a1", est(3, 2.5), [], [FakeRegion("a", 4.0, 2.5)], [])
    offer = server.offer_region("a1", Pose2D(3, 2.5, 0))
    assert isinstance(offer, PriorityWaypoint)
    region = server.registry.get(offer.region_id)
    assert region.state == CLAIMED and region.claimed_by == "a1"
    # the viewpoint looks at the region from free space within camera range
    assert math.hypot(offer.pose.x - 4.0, offer.pose.y - 2.5) <= 4.0
    bearing = math.atan2(2.5 - offer.pose.y, 4.0 - offer.pose.x)
    assert abs(math.remainder(bearing - offer.pose.yaw, 2 * math.pi)) < math.radians(30)
    assert server.offer_region("hsr", Pose2D(5, 2.5, 0)) is None
    server.release_region("a1", offer.region_id, inspected=False)
    again = server.offer_region("hsr", Pose2D(5, 2.5, 0))
    assert again is not None and again.region_id == offer.region_id


def test_nearest_region_by_path_distance_not_straight_line():
    server, _ = make_server()
    # robot in the left room at (5.5, 4.5): region A is 1 m away straight through the wall at x=6
    # but ~4 m by path (via the door); region B is 2.5 m away in its own room
    server.observe("a1", est(5.5, 4.5), [], [FakeRegion("A", 6.6, 4.5), FakeRegion("B", 3.0, 4.5)], [])
    offer = server.offer_region("a1", Pose2D(5.5, 4.5, 0))
    assert offer is not None
    reg = server.registry.get(offer.region_id)
    assert (reg.x, reg.y) == (3.0, 4.5)


def test_regions_merge_across_robots_and_camera_seen_ones_are_dropped():
    server, _ = make_server()
    server.observe("a1", est(3, 2.5), [], [FakeRegion("a1-1", 4.0, 2.5)], [])
    server.observe("hsr", est(5, 2.5), [], [FakeRegion("hsr-7", 4.2, 2.6, support=5)], [])
    live = [r for r in server.regions() if r.state == OPEN]
    assert len(live) == 1 and live[0].support == 5 and len(live[0].sources) == 2
    # a camera looks at the region: it is removed (marked inspected) and never offered
    server.observe("a1", est(2.5, 2.5), [camera_triangle(Pose2D(2.5, 2.5, 0.0), math.radians(60), 3.0)], [], [])
    assert server.regions()[0].state == INSPECTED
    assert server.offer_region("a1", Pose2D(3, 2.5, 0)) is None
    # a tracker re-reporting the same region does not resurrect it
    server.observe("hsr", est(5, 2.5), [], [FakeRegion("hsr-7", 4.2, 2.6, support=6)], [])
    assert server.offer_region("hsr", Pose2D(5, 2.5, 0)) is None


def test_no_regions_offered_without_live():
    server, _ = make_server(live=False)
    server.observe("a1", est(3, 2.5), [], [FakeRegion("a", 4.0, 2.5)], [])
    assert server.offer_region("a1", Pose2D(3, 2.5, 0)) is None


def _looks(robot, x, y, t0, n, view=(0.0, 0.0), dt=0.2, std=0.1, label="suitcase"):
    """``n`` detections of an object at (x, y) by ``robot`` from around ``view``, one frame every ``dt`` s."""
    return [Detection(label, x, y, t0 + k * dt, robot, robot_pose=Pose2D(view[0], view[1], 0.0), position_std=std)
            for k in range(n)]


def test_two_robots_seeing_one_object_make_one_confirmed_track_and_the_count_ends_it():
    server, clock = make_server()
    assert server.objects_total == 2 and not server.done()
    server.observe("a1", est(2, 3), [], [], _looks("a1", 2.05, 4.45, 1.0, 3, view=(2, 3)))
    assert server.confirmed_objects() == []                    # three frames of one robot: not yet an object
    assert not server.track_decided(server.object_tracks()[0].id)
    server.observe("hsr", est(3, 3), [], [], _looks("hsr", 1.95, 4.52, 1.5, 3, view=(3, 3)))
    (track,) = server.object_tracks()
    assert track.confirmed and track.robots == {"a1", "hsr"} and track.detections == 6
    assert server.track_decided(track.id)
    assert math.hypot(track.x - 2.0, track.y - 4.5) < 0.1 and not server.done()
    server.observe("hsr", est(10, 1), [], [], _looks("hsr", 10.4, 0.7, 3.0, 8, view=(10, 1.5)))  # 1.4 s in view
    assert [t.id for t in server.confirmed_objects()] == [track.id, server.object_tracks()[1].id]
    assert server.done()


def test_a_lone_false_alarm_is_never_confirmed_and_dies_on_camera_frames_that_see_nothing_there():
    server, clock = make_server()
    view = Pose2D(4.0, 2.5, 0.0)                  # facing +x, 2 m from the alarm
    cam = camera_triangle(view, math.radians(58.0), 4.0)
    server.observe("a1", est(4, 2.5), [cam], [], [Detection("suitcase", 6.0 - 0.5, 2.5, 0.0, "a1", range=1.5)])
    (alarm,) = server.object_tracks()
    for _ in range(10):                           # one frame per camera period, nothing detected there
        clock.advance(0.2)
        server.observe("a1", est(4, 2.5), [cam], [], [])
    assert alarm.id not in server.tracks and server.tracks.deleted == 1 and not alarm.confirmed
    assert server.track_decided(alarm.id), "a deleted track is decided: a robot's look at it can end"
    clock.advance(server.config.verify_after + 1.0)
    assert server.offer_track("hsr", Pose2D(3, 3, 0)) is None, "a deleted track is never offered again"


def test_camera_frames_behind_a_mapped_wall_or_faster_than_the_camera_do_not_count():
    server, clock = make_server()
    server.observe("hsr", est(9, 2.5), [], [], [Detection("suitcase", 9.0, 2.5, 0.0, "hsr", range=1.5)])
    (track,) = server.object_tracks()
    behind = camera_triangle(Pose2D(5.5, 3.5, 0.0), math.radians(58.0), 4.0)   # left room, through the wall
    assert behind.contains(np.array([[9.0, 2.5]]))[0]
    for _ in range(20):
        clock.advance(0.2)
        server.observe("a1", est(5.5, 3.5), [behind], [], [])
    assert track.misses == 0 and track.id in server.tracks
    seeing = camera_triangle(Pose2D(7.0, 2.5, 0.0), math.radians(58.0), 4.0)
    clock.advance(0.2)
    server.observe("a1", est(7, 2.5), [seeing], [], [])
    for _ in range(5):                            # five steps within one camera period: one frame
        clock.advance(0.03)
        server.observe("a1", est(7, 2.5), [seeing], [], [])
    assert track.misses == 1


def test_other_classes_do_not_count():
    server, _ = make_server()
    server.observe("a1", est(9, 4), [], [], _looks("a1", 9.0, 4.5, 1.0, 10, view=(9, 4), label="backpack"))
    assert len(server.object_tracks()) == 1 and server.object_tracks()[0].confirmed
    assert server.confirmed_objects() == [] and not server.done()


def test_an_unconfirmed_track_is_offered_for_a_second_look_claimed_and_again_until_its_claims_run_out():
    server, clock = make_server()
    server.observe("a1", est(2, 3), [], [], _looks("a1", 2.0, 4.5, 0.0, 1, view=(2, 3)))
    (track,) = server.object_tracks()
    assert server.offer_track("a1", Pose2D(2, 3, 0)) is None          # seen just now: the robot is still looking
    clock.advance(server.config.verify_after + 0.1)
    offer = server.offer_track("a1", Pose2D(2, 3, 0))
    assert offer is not None and offer.region_id == track.id
    assert math.hypot(offer.pose.x - 2.0, offer.pose.y - 4.5) <= 3.0
    assert server.offer_track("hsr", Pose2D(3, 3, 0)) is None          # claimed by the A1
    server.release_track("a1", track.id, True)       # looked at, the test undecided: one claim of three used
    assert not server.track_decided(track.id)
    again = server.offer_track("hsr", Pose2D(3, 3, 0))
    assert again is not None and again.region_id == track.id
    server.release_track("hsr", track.id, False)     # halted or not reached: the second
    assert server.offer_track("a1", Pose2D(2, 3, 0)) is not None
    server.release_track("a1", track.id, True)       # the third: given up
    assert server.offer_track("hsr", Pose2D(3, 3, 0)) is None
    # once confirmed, a track is no longer offered even when it was never looked at again
    server.observe("hsr", est(10, 1), [], [], _looks("hsr", 10.4, 0.7, 20.0, 1, view=(10, 1.5)))
    clock.advance(server.config.verify_after + 30.0)
    server.observe("hsr", est(10, 1), [], [], _looks("hsr", 10.4, 0.7, 21.0, 8, view=(10, 1.5)))
    clock.advance(server.config.verify_after + 0.1)
    assert server.offer_track("hsr", Pose2D(10, 1.5, 0)) is None


def test_a_track_decided_while_claimed_is_done_when_its_look_is_released():
    server, clock = make_server()
    server.observe("a1", est(2, 3), [], [], _looks("a1", 2.0, 4.5, 0.0, 1, view=(2, 3)))
    (track,) = server.object_tracks()
    clock.advance(server.config.verify_after + 0.1)
    assert server.offer_track("hsr", Pose2D(3, 3, 0)) is not None
    server.observe("hsr", est(3, 3), [], [], _looks("hsr", 2.0, 4.5, clock.now(), 8, view=(3, 3)))
    assert server.track_decided(track.id)
    server.release_track("hsr", track.id, True)
    entry = server.verify.get(server.verify.team_id("tracks", track.id))
    assert entry.state == INSPECTED and entry.attempts == 0, "a look that saw its track decided uses no claim"
    clock.advance(server.config.verify_after + 0.1)
    assert server.offer_track("a1", Pose2D(2, 3, 0)) is None
    with pytest.raises(InputError, match="verify_claims"):
        make_server(verify_claims=0)


def test_heartbeat_timeout_fails_robot_and_releases_claims():
    server, clock = make_server(realloc=False, timeout=2.0)
    server.initial_plans()
    server.observe("hsr", est(5, 2.5), [], [FakeRegion("r", 4.0, 2.5)], [])
    assert server.offer_region("hsr", Pose2D(5, 2.5, 0)) is not None
    for _ in range(30):
        clock.advance(0.1)
        server.observe("a1", est(1, 1, t=clock.now()), [], [], [])
    assert server.check_heartbeats() == ["hsr"]
    assert server.robots["hsr"].failed and server.robots["hsr"].reason == FailureReason.COMMS_LOST
    assert server.registry.claimed_by("hsr") == []
    assert server.offer_region("a1", Pose2D(3, 2.5, 0)) is not None  # released for the survivor
    assert server.offer_region("hsr", Pose2D(5, 2.5, 0)) is None    # a failed robot gets nothing
    assert server.plan_version("a1") == 1                              # no reallocation when off
    assert server.check_heartbeats() == []                             # reported once


def test_reallocation_replans_survivor_over_unobserved_work():
    server, clock = make_server(realloc=True)
    plans = server.initial_plans()
    hsr_area = np.asarray(plans["hsr"].path)
    # a1 has observed its own (left) room
    for x in (1.0, 3.0, 5.0):
        server.observe("a1", est(x, 2.5), [lidar_rectangle(Pose2D(x, 2.5, 0), 4.0, 4.0)], [], [])
    server.report_failure("hsr", FailureReason.BUMPED)
    assert server.failures[0][:2] == ("hsr", FailureReason.BUMPED)
    assert server.plan_version("a1") == 2 and server.plan_version("hsr") == 1
    new = np.asarray(server.plan_for("a1").path)
    # the survivor's new plan goes where the failed robot was going (the right room, x > 6)
    assert new[:, 0].max() > 6.5 and hsr_area[:, 0].max() > 6.5
    assert server.replans and server.replans[-1][1] == ["a1"]


def test_request_replan_of_a_subset():
    server, _ = make_server()
    server.initial_plans()
    before = server.plan_for("a1")
    server.request_replan(["hsr"])
    assert server.plan_version("hsr") == 2 and server.plan_version("a1") == 1
    assert server.plan_for("a1") is before and server.replans[-1][1] == ["hsr"]
    server.report_failure("hsr", FailureReason.FELL)
    server.request_replan(["hsr"])                       # a failed robot is not replanned
    assert server.plan_version("hsr") == 2 and not server.done()


def test_config_errors_are_clear():
    with pytest.raises(InputError, match="did you mean 'visual_cpp'"):
        ServerConfig(setting="visual_cp")
    with pytest.raises(InputError, match="unknown server parameter"):
        ServerConfig.from_dict({"setting": "lidar_cpp", "reallocate": True})
    with pytest.raises(InputError, match="object_count"):
        ServerConfig(object_count=0)
    with pytest.raises(InputError, match="unknown tracks parameter"):
        SearchServer(FakeWorld(), [RobotSpec("a1", Pose2D(1, 1), 0.5)], ServerConfig(tracks={"gat": 3}),
                     SimClock())


def test_registry_release_gives_up_after_attempts():
    reg = RegionRegistry()
    reg.merge("a1", [FakeRegion("x", 1.0, 1.0)], 0.0)
    rid = reg.available()[0].id
    for _ in range(2):
        reg.claim(rid, "a1", 0.0)
        with pytest.raises(ValueError, match="not available"):
            reg.claim(rid, "hsr", 0.0)
        reg.release(rid, "a1", inspected=False)
    assert reg.get(rid).state == NO_VIEWPOINT and reg.available() == []


def test_a_claim_halted_by_its_holders_tree_is_open_again_and_no_attempt():
    reg = RegionRegistry()
    reg.merge("a1", [FakeRegion("x", 1.0, 1.0)], 0.0)
    rid = reg.available()[0].id
    for _ in range(5):                            # yields and preemptions, however many
        reg.claim(rid, "a1", 0.0)
        reg.release(rid, "a1", inspected=False, halted=True)
    assert reg.get(rid).state == OPEN and reg.get(rid).attempts == 0
    reg.claim(rid, "hsr", 0.0)
    reg.release(rid, "hsr", inspected=False)
    assert reg.get(rid).attempts == 1 and reg.get(rid).state == OPEN


def test_a_halted_track_claim_is_offered_again_without_using_one_of_its_claims():
    server, clock = make_server(verify_claims=1)
    server.observe("a1", est(2, 3), [], [], _looks("a1", 2.0, 4.5, 0.0, 1, view=(2, 3)))
    (track,) = server.object_tracks()
    clock.advance(server.config.verify_after + 0.1)
    for robot in ("a1", "hsr", "a1"):
        assert server.offer_track(robot, Pose2D(2, 3, 0)) is not None
        server.release_track(robot, track.id, False, halted=True)
    assert server.offer_track("hsr", Pose2D(3, 3, 0)) is not None
    server.release_track("hsr", track.id, False)          # not reached: its one claim
    assert server.offer_track("a1", Pose2D(2, 3, 0)) is None


def test_reallocation_from_a_drifted_pose_near_a_wall():
    """Estimates drift: a survivor believed 0.1 m from a wall (inside its inflation) is still replanned."""
    server, _ = make_server(realloc=True)
    server.initial_plans()
    server.observe("a1", est(0.1, 2.5), [], [], [])
    server.report_failure("hsr", FailureReason.FELL)
    plan = server.plan_for("a1")
    assert server.plan_version("a1") == 2 and len(plan.waypoints) > 0


class ClosedWorld(FakeWorld):
    """The two rooms without the door: a robot in one room cannot reach the other."""

    def __init__(self):
        super().__init__()
        self.map = VectorMap(np.array([(0, 0, 12, 0), (12, 0, 12, 5), (12, 5, 0, 5), (0, 5, 0, 0), (6, 0, 6, 5)],
                                      dtype=float), "closed")


def test_region_unreachable_for_one_robot_stays_open_for_the_other():
    team = [RobotSpec("a1", Pose2D(1, 1, 0), 0.5, 0.25), RobotSpec("hsr", Pose2D(11, 4, math.pi), 0.3, 0.25)]
    server = SearchServer(ClosedWorld(), team, ServerConfig(live=True), SimClock())
    server.observe("a1", est(2, 2.5), [], [FakeRegion("a", 3.0, 2.5)], [])
    assert server.offer_region("hsr", Pose2D(11, 4, 0)) is None      # other side of a closed wall
    assert server.registry.available() and server.registry.all()[0].state == OPEN
    offer = server.offer_region("a1", Pose2D(2, 2.5, 0))
    assert offer is not None and offer.pose.x < 6.0


class PocketWorld(FakeWorld):
    """The left room has a 0.45 m pocket (too narrow for any robot) open towards the room."""

    def __init__(self):
        super().__init__()
        extra = np.array([(3.0, 0.0, 3.0, 1.0), (3.45, 0.0, 3.45, 1.0)], dtype=float)
        self.map = VectorMap(np.vstack([self.map.segments, extra]), "pocket")


def test_region_in_a_pocket_no_robot_enters_is_offered_from_outside():
    team = [RobotSpec("a1", Pose2D(1, 3, 0), 0.5, 0.25)]
    server = SearchServer(PocketWorld(), team, ServerConfig(live=True), SimClock())
    server.observe("a1", est(1, 3), [], [FakeRegion("p", 3.22, 0.3)], [])
    offer = server.offer_region("a1", Pose2D(1, 3, 0))
    assert offer is not None
    # the viewpoint is outside the pocket, above its mouth, looking down into it
    assert offer.pose.y > 1.0 and 2.5 < offer.pose.x < 4.0
    assert abs(math.remainder(offer.pose.yaw - math.atan2(0.3 - offer.pose.y, 3.22 - offer.pose.x), 2 * math.pi)) < 0.1
