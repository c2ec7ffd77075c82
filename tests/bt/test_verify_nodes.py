"""VerifyTrack and InspectRemaining: a second look at unconfirmed tracks, and open claims after coverage."""

from __future__ import annotations

import textwrap
from pathlib import Path

from py_trees.common import Status

from live_bt.bt.context import RobotContext
from live_bt.clock import SimClock
from live_bt.executive.waypoint_manager import WaypointManager
from live_bt.geometry import Pose2D
from live_bt.mission.tree_spec import build_tree, load_tree_file
from live_bt.robot import FailureReason, NavStatus
from live_bt.team.port import PriorityWaypoint
from live_bt.testing.fakes import FakeRobot, FakeServer

ROOT = Path(__file__).resolve().parents[2]


def make(tmp_path, tree_yaml: str, waypoints=((1, 0, 0),)):
    path = tmp_path / "tree.yaml"
    path.write_text(textwrap.dedent(tree_yaml))
    clock = SimClock()
    robot = FakeRobot("r1", clock)
    server = FakeServer()
    server.set_plan("r1", waypoints)
    ctx = RobotContext("r1", robot, clock, WaypointManager(10.0), server)
    return build_tree(load_tree_file(path), ctx), robot, server, ctx, clock


def test_verify_track_drives_looks_and_gives_the_track_back(tmp_path):
    root, robot, server, ctx, clock = make(tmp_path, "root: {VerifyTrack: {look: 1.0}}")
    root.tick_once()
    assert root.status == Status.FAILURE and robot.goals == []          # nothing to verify
    server.track_offers.append(PriorityWaypoint("T4", Pose2D(2, 1, 0.5)))
    root.tick_once()                                                   # initialise: the offer, the goal sent
    assert root.status == Status.RUNNING and robot.goals == [Pose2D(2, 1, 0.5)] and ctx.state == "verifying"
    robot.current.succeed()
    root.tick_once()
    assert root.status == Status.RUNNING and server.tracks_released == []    # holding still, looking
    clock.advance(1.0)
    root.tick_once()
    assert root.status == Status.SUCCESS and server.tracks_released == [("r1", "T4", True)]
    assert server.released == []                                         # never a region's release


def test_verify_track_holds_until_the_server_decides_the_track_at_most_look(tmp_path):
    root, robot, server, ctx, clock = make(tmp_path, "root: {VerifyTrack: {look: 10.0}}")
    server.track_offers += [PriorityWaypoint("T4", Pose2D(2, 1, 0)), PriorityWaypoint("T5", Pose2D(3, 1, 0))]
    root.tick_once()
    robot.current.succeed()
    root.tick_once()
    for _ in range(5):                                                 # 2.5 s: the test has not decided yet
        clock.advance(0.5)
        root.tick_once()
        assert root.status == Status.RUNNING and server.tracks_released == []
    server.tracks_decided.add("T4")                                    # confirmed (or deleted) by the frames
    root.tick_once()
    assert root.status == Status.SUCCESS and server.tracks_released == [("r1", "T4", True)]
    assert clock.now() < 10.0
    root.tick_once()                                                   # T5: never decided, held 10 s
    robot.current.succeed()
    root.tick_once()
    start = clock.now()
    while root.status == Status.RUNNING:
        clock.advance(0.5)
        root.tick_once()
    assert root.status == Status.SUCCESS and clock.now() - start >= 10.0 - 1e-9
    assert server.tracks_released[-1] == ("r1", "T5", True)


def test_verify_track_halted_or_failed_gives_the_claim_back_unlooked(tmp_path):
    root, robot, server, ctx, clock = make(tmp_path, "root: {VerifyTrack: {look: 1.0}}")
    server.track_offers += [PriorityWaypoint("T1", Pose2D(2, 1, 0)), PriorityWaypoint("T2", Pose2D(3, 1, 0))]
    root.tick_once()
    handle = robot.current
    root.stop(Status.INVALID)                                          # halted (preempted) mid-drive
    assert handle.status is NavStatus.CANCELLED and server.tracks_released == [("r1", "T1", False)]
    assert server.halted == ["T1"]                                     # no failed attempt: offered again
    root.tick_once()
    robot.current.fail(FailureReason.UNREACHABLE)
    root.tick_once()
    assert root.status == Status.FAILURE and server.tracks_released[-1] == ("r1", "T2", False)
    assert server.halted == ["T1"]                                     # unreachable: a failed attempt


def test_inspect_remaining_takes_regions_then_tracks_until_none_remain(tmp_path):
    root, robot, server, ctx, clock = make(tmp_path, "root: InspectRemaining")
    server.region_offers.append(PriorityWaypoint("R3", Pose2D(4, 0, 0)))
    server.track_offers.append(PriorityWaypoint("T2", Pose2D(5, 0, 0)))
    root.tick_once()
    assert robot.goals == [Pose2D(4, 0, 0)] and ctx.state == "inspecting remaining"
    robot.current.succeed()
    root.tick_once()                                                   # region done
    assert server.released == [("r1", "R3", True)] and root.status == Status.RUNNING
    root.tick_once()                                                   # on to the track
    assert robot.goals[-1] == Pose2D(5, 0, 0)
    robot.current.succeed()
    root.tick_once()
    root.tick_once()
    assert server.tracks_released == [("r1", "T2", True)] and root.status == Status.RUNNING   # waits: settle
    assert ctx.state == "waiting for work"
    clock.advance(10.0)
    root.tick_once()
    assert root.status == Status.SUCCESS                               # none came: done


def test_inspect_remaining_stops_once_the_objects_are_confirmed(tmp_path):
    root, robot, server, ctx, clock = make(tmp_path, "root: InspectRemaining")
    server.region_offers.append(PriorityWaypoint("R3", Pose2D(4, 0, 0)))
    root.tick_once()
    server.finished = True
    root.tick_once()
    assert root.status == Status.SUCCESS


AFTER_COVERAGE = """
root:
  Sequence:
    memory: true
    children:
      - Preempt:
          children:
            - Sequence: {memory: false, children: [RegionAvailable, InspectRegion]}
            - FollowCoverage
      - InspectRemaining
"""


def test_after_coverage_the_robot_goes_on_to_open_claims(tmp_path):
    root, robot, server, ctx, clock = make(tmp_path, AFTER_COVERAGE)
    server.region_offers.append(PriorityWaypoint("R9", Pose2D(7, 0, 0)))
    root.tick_once()
    assert robot.goals == [Pose2D(1, 0, 0)]                            # coverage first: no offer taken
    assert server.region_offers
    robot.current.succeed()
    root.tick_once()                                                   # coverage done: the open region next
    assert robot.goals[-1] == Pose2D(7, 0, 0) and root.status == Status.RUNNING
    robot.current.succeed()
    root.tick_once()
    root.tick_once()                                                   # none left: waiting
    assert root.status == Status.RUNNING
    clock.advance(10.0)
    root.tick_once()                                                   # none came, no teammate moving: done
    assert server.released == [("r1", "R9", True)] and root.status == Status.SUCCESS


def test_after_coverage_the_robot_waits_for_what_a_searching_teammate_opens(tmp_path):
    """Coverage ends with nothing on offer while a teammate still drives: the robot waits, and goes to the
    region the teammate's search opens later; it ends once the teammate has stood still ``settle`` s."""
    root, robot, server, ctx, clock = make(tmp_path, AFTER_COVERAGE)
    server.poses["r2"] = Pose2D(0, 5, 0)
    root.tick_once()
    robot.current.succeed()
    root.tick_once()                                                   # coverage done, nothing on offer
    assert root.status == Status.RUNNING and ctx.state == "waiting for work" and len(robot.goals) == 1
    for k in range(1, 31):                                             # 30 s of the teammate searching on
        clock.advance(1.0)
        server.poses["r2"] = Pose2D(0.3 * k, 5, 0)
        root.tick_once()
        assert root.status == Status.RUNNING
    server.region_offers.append(PriorityWaypoint("R5", Pose2D(6, 2, 0)))
    root.tick_once()
    assert robot.goals[-1] == Pose2D(6, 2, 0) and ctx.state == "inspecting remaining"
    robot.current.succeed()
    root.tick_once()
    clock.advance(1.0)
    root.tick_once()                                                   # looked: the region back, waiting again
    assert server.released == [("r1", "R5", True)] and root.status == Status.RUNNING
    server.poses["r2"] = Pose2D(9.05, 5, 0.05)                         # the teammate's estimate creeping: standing
    clock.advance(9.0)
    root.tick_once()
    assert root.status == Status.RUNNING                               # 9 s of waiting: not settled yet
    clock.advance(1.0)
    root.tick_once()
    assert root.status == Status.SUCCESS


def test_after_coverage_a_track_not_yet_offered_is_waited_for(tmp_path):
    """A lone robot's coverage ends just after it saw an unconfirmed track (the server offers a track only
    once it went unseen for a while): the robot waits and verifies it instead of ending at once."""
    root, robot, server, ctx, clock = make(tmp_path, AFTER_COVERAGE)
    root.tick_once()
    robot.current.succeed()
    root.tick_once()
    assert root.status == Status.RUNNING and robot.goals == [Pose2D(1, 0, 0)]
    clock.advance(5.0)
    server.track_offers.append(PriorityWaypoint("T7", Pose2D(2, 3, 0)))
    root.tick_once()
    assert robot.goals[-1] == Pose2D(2, 3, 0) and root.status == Status.RUNNING


def test_inspect_remaining_with_no_settle_ends_at_once_when_none_is_offered(tmp_path):
    root, robot, server, ctx, clock = make(tmp_path, "root: {InspectRemaining: {settle: 0}}")
    server.poses["r2"] = Pose2D(0, 5, 0)
    root.tick_once()
    assert root.status == Status.SUCCESS and robot.goals == []


def test_the_shipped_tree_covers_a_plan_reallocated_while_it_waits(tmp_path):
    """live_realloc's tree: coverage done, the robot waits for work; a teammate fails and the server hands this
    robot a new plan: it drives that plan next (the runtime resumes only a finished tree on a new plan)."""
    clock = SimClock()
    robot = FakeRobot("r1", clock)
    server = FakeServer()
    server.set_plan("r1", [(1, 0, 0)])
    server.poses["r2"] = Pose2D(0, 5, 0)
    ctx = RobotContext("r1", robot, clock, WaypointManager(10.0), server)
    root = build_tree(load_tree_file(ROOT / "missions" / "trees" / "search_realloc.yaml"), ctx)
    for _ in range(30):                                                # 3 s: drive the 1 m plan, then wait
        clock.advance(0.1)
        root.tick_once()
    assert robot.goals == [Pose2D(1, 0, 0)] and root.status == Status.RUNNING and ctx.state == "waiting for work"
    server.set_plan("r1", [(3, 0, 0), (3, 2, 0)])                      # reallocated: the teammate is out
    clock.advance(0.1)
    root.tick_once()
    assert robot.goals[-1] == Pose2D(3, 0, 0) and ctx.state == "covering"
