"""InspectRemaining against the real search server: a track seen just before a robot's coverage ends is verified."""

from __future__ import annotations

import math
import textwrap

import numpy as np
from py_trees.common import Status

from live_bt.bt.context import RobotContext
from live_bt.clock import SimClock
from live_bt.coverage import RobotSpec
from live_bt.detection import Detection
from live_bt.executive.waypoint_manager import WaypointManager
from live_bt.geometry import Pose2D
from live_bt.maps.convert import rasterize
from live_bt.maps.vectormap import VectorMap
from live_bt.mission.tree_spec import build_tree, load_tree_file
from live_bt.team.region_registry import NO_VIEWPOINT
from live_bt.team.search_server import SearchServer, ServerConfig
from live_bt.testing.fakes import FakeRobot


class RoomWorld:
    """One 6 x 5 m room."""

    name = "room"

    def __init__(self):
        segs = [(0, 0, 6, 0), (6, 0, 6, 5), (6, 5, 0, 5), (0, 5, 0, 0)]
        self.map = VectorMap(np.array(segs, dtype=float), "room")

    def static_grid(self, resolution):
        return rasterize(self.map, resolution)


def test_a_track_seen_as_coverage_ends_is_waited_for_and_verified(tmp_path):
    clock = SimClock()
    team = [RobotSpec("a1", Pose2D(1, 1, 0), 0.5, 0.25), RobotSpec("hsr", Pose2D(5, 4, math.pi), 0.3, 0.25)]
    server = SearchServer(RoomWorld(), team, ServerConfig(live=True, object_count=2), clock)
    # the HSR sees one suitcase frame: an unconfirmed track, offered for a second look only verify_after s later
    server.observe("hsr", None, [], [], [Detection("suitcase", 2.0, 4.3, 0.0, "hsr", robot_pose=Pose2D(4, 3, 0),
                                                   position_std=0.1)])
    (track,) = server.object_tracks()
    assert not track.confirmed
    path = tmp_path / "tree.yaml"
    path.write_text(textwrap.dedent("root: {InspectRemaining: {look: 1.0}}"))
    robot = FakeRobot("a1", clock, start=Pose2D(1, 1, 0))
    ctx = RobotContext("a1", robot, clock, WaypointManager(20.0), server)
    root = build_tree(load_tree_file(path), ctx)
    clock.advance(0.5)
    root.tick_once()                                   # the A1's coverage is done: nothing on offer yet
    assert root.status == Status.RUNNING and robot.goals == [] and ctx.state == "waiting for work"
    while not robot.goals and clock.now() < 8.0:
        clock.advance(0.1)
        root.tick_once()
    assert robot.goals and clock.now() >= server.config.verify_after
    assert server.verify.get(server.verify.team_id("tracks", track.id)).claimed_by == "a1"
    while root.status == Status.RUNNING and clock.now() < 40.0:
        clock.advance(0.1)
        root.tick_once()
    assert root.status == Status.SUCCESS
    # the fake robot's camera gives the server no frames: the test never decides the track, so each look ends
    # with it undecided and it is offered again, until its claims run out
    entry = server.verify.get(server.verify.team_id("tracks", track.id))
    assert entry.state == NO_VIEWPOINT and entry.attempts == server.config.verify_claims
    goal = robot.goals[-1]
    assert math.hypot(goal.x - 2.0, goal.y - 4.3) <= 4.0 and robot.true_pose == goal
