"""Tick-by-tick behaviour of the node library: coverage, preemption and resume, rate limit, recovery, cancel."""

from __future__ import annotations

import textwrap

import py_trees
import pytest
from py_trees.common import Status

from live_bt.bt.context import RobotContext
from live_bt.bt.nav_action import NavigationAction
from live_bt.bt.node_spec import register
from live_bt.bt.registry import node_types
from live_bt.clock import SimClock
from live_bt.executive.waypoint_manager import WaypointManager
from live_bt.fields import Param
from live_bt.geometry import Pose2D
from live_bt.mission.loader import shipped_missions
from live_bt.mission.tree_spec import build_tree, load_tree_file
from live_bt.robot import FailureReason, NavStatus
from live_bt.team.port import PriorityWaypoint
from live_bt.testing.fakes import FakePlan, FakeRobot, FakeServer

WAYPOINTS = [(1, 0, 0), (2, 0, 0), (3, 0, 0)]


def make(tmp_path, tree_yaml: str, *, auto=False, interval=10.0, waypoints=WAYPOINTS, speed=1.0):
    path = tmp_path / "tree.yaml"
    path.write_text(textwrap.dedent(tree_yaml))
    clock = SimClock()
    robot = FakeRobot("r1", clock, auto=auto, speed=speed)
    server = FakeServer()
    server.set_plan("r1", waypoints)
    ctx = RobotContext("r1", robot, clock, WaypointManager(interval), server)
    root = build_tree(load_tree_file(path), ctx)
    return root, robot, server, ctx, clock


PREEMPT = """
root:
  Preempt:
    children:
      - Sequence: {memory: false, children: [RegionAvailable, InspectRegion]}
      - FollowCoverage
"""


def test_follow_coverage_drives_waypoints_in_order_then_succeeds(tmp_path):
    root, robot, server, ctx, clock = make(tmp_path, "root: FollowCoverage", auto=True)
    statuses = []
    for _ in range(100):
        root.tick_once()
        statuses.append(root.status)
        if root.status != Status.RUNNING:
            break
        clock.advance(0.1)
    assert root.status == Status.SUCCESS
    assert [g.as_tuple() for g in robot.goals] == [(1, 0, 0), (2, 0, 0), (3, 0, 0)]
    assert statuses.count(Status.RUNNING) >= 25            # 3 m at 1 m/s in 0.1 s ticks


def test_preemption_cancels_coverage_visits_priority_and_resumes_same_waypoint(tmp_path):
    root, robot, server, ctx, clock = make(tmp_path, PREEMPT)
    root.tick_once()
    assert root.status == Status.RUNNING and robot.goals == [Pose2D(1, 0, 0)]
    cover_handle = robot.current
    assert ctx.waypoints.offer(PriorityWaypoint("reg-7", Pose2D(5, 5, 1.0)), clock.now())
    root.tick_once()                                      # the interrupt branch takes over
    assert cover_handle.status is NavStatus.CANCELLED     # coverage's handle cancelled when preempted
    assert robot.goals[-1] == Pose2D(5, 5, 1.0) and ctx.state == "inspecting"
    root.tick_once()
    assert len(robot.handles) == 2                        # still visiting: no new goal each tick
    robot.current.succeed()
    root.tick_once()                                      # visit done -> resume the global path at once
    assert server.released == [("r1", "reg-7", True)]
    assert robot.goals[-1] == Pose2D(1, 0, 0)             # where it left off, not the next waypoint
    assert root.status == Status.RUNNING
    for _ in range(3):
        robot.current.succeed()
        root.tick_once()
    assert root.status == Status.SUCCESS
    assert [g.x for g in robot.goals] == [1, 5, 1, 2, 3]
    assert ctx.waypoints.history == [("priority", "reg-7"), ("global", 0), ("global", 1), ("global", 2)]


def test_priority_rate_limit_one_per_interval(tmp_path):
    root, robot, server, ctx, clock = make(tmp_path, PREEMPT, interval=10.0)
    wpm = ctx.waypoints
    root.tick_once()
    accepted = []
    for step in range(0, 250):                             # 25 s, a priority waypoint offered at every step
        now = clock.now()
        if wpm.offer(PriorityWaypoint(f"reg{step}", Pose2D(9, 9)), now):
            accepted.append(round(now, 3))
        root.tick_once()
        if wpm.has_priority and robot.current.goal == Pose2D(9, 9) and robot.current.status is NavStatus.RUNNING:
            robot.current.succeed()                        # every visit ends at once
        clock.advance(0.1)
    assert accepted == [0.0, 10.0, 20.0]
    assert wpm.priority_count == 3


def test_waypoint_manager_offer_refused_while_visiting_and_resume_index():
    wpm = WaypointManager(min_priority_interval=0.0)
    wpm.set_path([Pose2D(i, 0) for i in range(4)], version=1)
    assert wpm.reached() == Pose2D(1, 0)
    assert wpm.offer(PriorityWaypoint("a", Pose2D(9, 9)), 0.0)
    assert not wpm.offer(PriorityWaypoint("b", Pose2D(8, 8)), 0.0)   # one at a time
    assert wpm.current_goal() == Pose2D(9, 9) and wpm.current_global() == Pose2D(1, 0)
    wpm.priority_done()
    assert wpm.current_goal() == Pose2D(1, 0)


RECOVERY = """
root:
  Recovery:
    number_of_retries: {n}
    children:
      - FollowCoverage
      - RoundRobin:
          children:
            - Wait: {{duration: 0.0}}
"""


def test_recovery_robot_fails_twice_then_succeeds(tmp_path):
    root, robot, server, ctx, clock = make(tmp_path, RECOVERY.format(n=3), auto=True, waypoints=[(1, 0, 0)])
    robot.fail_next = [FailureReason.STUCK, FailureReason.STUCK]
    for _ in range(50):
        root.tick_once()
        if root.status != Status.RUNNING:
            break
        clock.advance(0.1)
    assert root.status == Status.SUCCESS
    assert ctx.recoveries == 2
    assert len(robot.handles) == 3                          # two failed attempts, then the one that succeeded
    assert [h.status for h in robot.handles] == [NavStatus.FAILED, NavStatus.FAILED, NavStatus.SUCCEEDED]


def test_recovery_gives_up_after_number_of_retries(tmp_path):
    root, robot, server, ctx, clock = make(tmp_path, RECOVERY.format(n=1), auto=True, waypoints=[(1, 0, 0)])
    robot.fail_next = [FailureReason.STUCK] * 5
    for _ in range(50):
        root.tick_once()
        if root.status != Status.RUNNING:
            break
        clock.advance(0.1)
    assert root.status == Status.FAILURE
    assert ctx.recoveries == 1 and len(robot.handles) == 2
    assert ctx.last_failure is FailureReason.STUCK


def test_recovery_fails_when_the_recovery_fails(tmp_path):
    tree = RECOVERY.format(n=5).replace("- Wait: {duration: 0.0}", "- AlwaysFailure")
    root, robot, server, ctx, clock = make(tmp_path, tree, auto=True, waypoints=[(1, 0, 0)])
    robot.fail_next = [FailureReason.STUCK]
    root.tick_once()
    clock.advance(0.1)
    root.tick_once()
    assert root.status == Status.FAILURE and ctx.recoveries == 0


def test_round_robin_rotates_recoveries_back_up_wait_replan(tmp_path):
    tree = """
    root:
      Recovery:
        number_of_retries: 4
        children:
          - FollowCoverage
          - RoundRobin:
              children:
                - BackUp: {distance: 0.5}
                - Wait: {duration: 1.0}
                - RequestReplan
    """
    root, robot, server, ctx, clock = make(tmp_path, tree, waypoints=[(2, 0, 0)])
    server.replan_plans["r1"] = FakePlan([Pose2D(4, 4)])
    ran = []
    root.tick_once()
    robot.current.fail(FailureReason.STUCK)                 # 1st coverage attempt fails
    root.tick_once()
    ran.append(root.tip().name)
    assert robot.current.goal == Pose2D(-0.5, 0.0, 0.0)     # backing up 0.5 m behind the pose
    robot.current.succeed()
    root.tick_once()                                        # back-up done -> coverage retried in the same tick
    assert robot.current.goal == Pose2D(2, 0, 0)
    robot.current.fail(FailureReason.STUCK)                 # 2nd attempt fails
    root.tick_once()
    ran.append(root.tip().name)
    clock.advance(1.0)
    root.tick_once()
    robot.current.fail(FailureReason.STUCK)                 # 3rd attempt fails
    root.tick_once()                                        # RequestReplan succeeds at once, coverage restarts
    ran.append("RequestReplan" if server.replans else "?")
    assert ran == ["BackUp", "Wait", "RequestReplan"]
    assert server.replans == [["r1"]] and robot.current.goal == Pose2D(4, 4)
    robot.current.succeed()
    root.tick_once()
    assert root.status == Status.SUCCESS and ctx.recoveries == 3


INSPECT_OR_COVER = """
root:
  Preempt:
    children:
      - Sequence:
          memory: false
          children: [RegionAvailable, %s]
      - FollowCoverage
"""


def test_timeout_halts_inspection_and_cancels_its_handle(tmp_path):
    tree = INSPECT_OR_COVER % "{Timeout: {duration: 2.0, child: InspectRegion}}"
    root, robot, server, ctx, clock = make(tmp_path, tree)
    assert not ctx.waypoints.offer(PriorityWaypoint("early", Pose2D(7, 7)), 0.0)   # no global path yet: refused
    root.tick_once()
    assert ctx.waypoints.offer(PriorityWaypoint("slow", Pose2D(7, 7)), 0.0)
    root.tick_once()
    visit = robot.current
    assert visit.goal == Pose2D(7, 7)
    for _ in range(25):
        clock.advance(0.1)
        root.tick_once()
    assert visit.status is NavStatus.CANCELLED             # halted by the timeout: cancelled, not left running
    assert server.released == [("r1", "slow", False)]      # the region goes back to the team
    assert server.halted == ["slow"], "halted by a decorator: the node cannot tell a timeout from a yield"
    assert robot.current.goal == Pose2D(1, 0, 0) and root.status == Status.RUNNING


def test_an_inspection_past_its_own_timeout_fails_as_an_attempt_and_cancels_its_goal(tmp_path):
    root, robot, server, ctx, clock = make(tmp_path, INSPECT_OR_COVER % "{InspectRegion: {look: 1.0, timeout: 2.0}}")
    root.tick_once()
    assert ctx.waypoints.offer(PriorityWaypoint("slow", Pose2D(7, 7)), 0.0)
    root.tick_once()
    visit = robot.current
    for _ in range(19):
        clock.advance(0.1)
        root.tick_once()
    assert server.released == [] and visit.status is NavStatus.RUNNING   # 1.9 s of its 2 s
    clock.advance(0.1)
    root.tick_once()
    assert visit.status is NavStatus.CANCELLED
    assert server.released == [("r1", "slow", False)] and server.halted == []   # a failed attempt, not a halt
    assert robot.current.goal == Pose2D(1, 0, 0) and root.status == Status.RUNNING


LOOK = INSPECT_OR_COVER % "{InspectRegion: {look: 1.0}}"


def test_inspection_holds_still_for_its_look_before_releasing_the_region(tmp_path):
    root, robot, server, ctx, clock = make(tmp_path, LOOK)
    root.tick_once()
    assert ctx.waypoints.offer(PriorityWaypoint("reg-1", Pose2D(5, 5, 1.0)), clock.now())
    root.tick_once()
    robot.current.succeed()
    goals = len(robot.goals)
    for _ in range(9):                                     # 0.9 s of the 1 s look: no release, no new goal
        root.tick_once()
        clock.advance(0.1)
        assert server.released == [] and len(robot.goals) == goals and ctx.state == "inspecting"
    clock.advance(0.1)
    root.tick_once()
    assert server.released == [("r1", "reg-1", True)]
    assert robot.goals[-1] == Pose2D(1, 0, 0)              # coverage resumes once the look is over


def test_an_inspection_halted_while_looking_gives_the_region_back(tmp_path):
    root, robot, server, ctx, clock = make(tmp_path, LOOK)
    root.tick_once()
    ctx.waypoints.offer(PriorityWaypoint("reg-2", Pose2D(5, 5, 1.0)), clock.now())
    root.tick_once()
    robot.current.succeed()
    root.tick_once()
    root.stop(Status.INVALID)
    assert server.released == [("r1", "reg-2", False)] and server.halted == ["reg-2"]


def test_replan_restarts_follow_coverage_on_new_plan(tmp_path):
    root, robot, server, ctx, clock = make(tmp_path, "root: FollowCoverage")
    root.tick_once()
    old = robot.current
    server.plans["r1"] = FakePlan([Pose2D(-1, -1), Pose2D(-2, -2)])
    server.versions["r1"] += 1
    root.tick_once()
    assert old.status is NavStatus.CANCELLED and robot.current.goal == Pose2D(-1, -1)


def test_shipped_tree_reports_failure_of_a_dead_robot(tmp_path):
    tree_file = shipped_missions()["live"].parent / "trees" / "search.yaml"
    (tmp_path / "subtrees.yaml").write_text((tree_file.parent / "subtrees.yaml").read_text())   # its include
    root, robot, server, ctx, clock = make(tmp_path, tree_file.read_text(), auto=True)
    root.tick_once()
    clock.advance(0.1)
    robot.dead = FailureReason.FELL
    robot.current.fail(FailureReason.FELL)
    root.tick_once()
    assert server.failures == [("r1", FailureReason.FELL)]
    assert ctx.failed and ctx.state == "failed" and root.status == Status.SUCCESS
    root.tick_once()
    assert server.failures == [("r1", FailureReason.FELL)]  # reported once


def test_shipped_tree_stops_when_objects_confirmed(tmp_path):
    tree_file = shipped_missions()["live"].parent / "trees" / "search.yaml"
    (tmp_path / "subtrees.yaml").write_text((tree_file.parent / "subtrees.yaml").read_text())   # its include
    root, robot, server, ctx, clock = make(tmp_path, tree_file.read_text(), auto=True)
    root.tick_once()
    handle = robot.current
    server.finished = True
    root.tick_once()
    assert root.status == Status.SUCCESS
    assert handle.status is NavStatus.CANCELLED            # the search branch was halted by the higher priority


@pytest.mark.parametrize("unreachable_skips", [True, False])
def test_follow_coverage_unreachable_waypoint(tmp_path, unreachable_skips):
    tree = f"root: {{FollowCoverage: {{skip_unreachable: {str(unreachable_skips).lower()}}}}}"
    root, robot, server, ctx, clock = make(tmp_path, tree, auto=True)
    robot.fail_next = [FailureReason.UNREACHABLE]
    for _ in range(100):
        root.tick_once()
        if root.status != Status.RUNNING:
            break
        clock.advance(0.1)
    if unreachable_skips:
        assert root.status == Status.SUCCESS and [g.x for g in robot.goals] == [1, 2, 3]
    else:
        assert root.status == Status.FAILURE and ctx.last_failure is FailureReason.UNREACHABLE


@pytest.mark.parametrize("tree,ticks,expected", [
    ("root: {Retry: {num_failures: 3, child: AlwaysFailure}}", 3, [Status.RUNNING, Status.RUNNING, Status.FAILURE]),
    ("root: {Inverter: {child: AlwaysFailure}}", 1, [Status.SUCCESS]),
    ("root: {OneShot: {child: AlwaysSuccess}}", 2, [Status.SUCCESS, Status.SUCCESS]),
    ("root: {Repeat: {num_success: 2, child: AlwaysSuccess}}", 2, [Status.RUNNING, Status.SUCCESS]),
    ("root: {Parallel: {policy: success_on_one, children: [AlwaysRunning, AlwaysSuccess]}}", 1, [Status.SUCCESS]),
    ("root: {Parallel: {children: [AlwaysRunning, AlwaysSuccess]}}", 2, [Status.RUNNING, Status.RUNNING]),
    ("root: {Parallel: {children: [AlwaysFailure, AlwaysRunning]}}", 1, [Status.FAILURE]),
    ("root: {Sequence: {children: [AlwaysSuccess, AlwaysFailure]}}", 1, [Status.FAILURE]),
    ("root: {Selector: {children: [AlwaysFailure, AlwaysRunning]}}", 1, [Status.RUNNING]),
    ("root: {FailureIsSuccess: {child: AlwaysFailure}}", 1, [Status.SUCCESS]),
    ("root: {SuccessIsFailure: {child: AlwaysSuccess}}", 1, [Status.FAILURE]),
    ("root: {RunningIsFailure: {child: AlwaysRunning}}", 1, [Status.FAILURE]),
    ("root: {Sequence: {children: [{Wait: {duration: 0.25}}, Stop]}}", 4,
     [Status.RUNNING, Status.RUNNING, Status.RUNNING, Status.SUCCESS]),
])
def test_composites_and_decorators_from_yaml(tmp_path, tree, ticks, expected):
    root, robot, server, ctx, clock = make(tmp_path, tree)
    got = []
    for _ in range(ticks):
        root.tick_once()
        got.append(root.status)
        clock.advance(0.1)
    assert got == expected


def test_subtree_uses_build_their_own_copies(tmp_path):
    tree = """
    root: {Sequence: {children: [{Subtree: {tree: P}}, {Subtree: {tree: P}}]}}
    subtrees:
      P: {Wait: {name: Pause, duration: 0.0}}
    """
    root, robot, server, ctx, clock = make(tmp_path, tree)
    a, b = root.children
    assert a is not b and a.name == b.name == "Pause"
    root.tick_once()
    assert root.status == Status.SUCCESS


def test_recovery_count_resets_when_a_waypoint_is_reached(tmp_path):
    tree = RECOVERY.format(n=1).replace("number_of_retries: 1", "number_of_retries: 1\n    reset_on_progress: true")
    root, robot, server, ctx, clock = make(tmp_path, tree, waypoints=[(1, 0, 0), (2, 0, 0), (3, 0, 0)])
    for _ in range(3):                                      # every waypoint fails once, then works
        root.tick_once()
        robot.current.fail(FailureReason.STUCK)
        root.tick_once()                                    # Wait(0) recovery succeeds, the waypoint is retried
        robot.current.succeed()
    root.tick_once()
    assert root.status == Status.SUCCESS and ctx.recoveries == 3 and ctx.progress == 3
    plain, robot2, _, ctx2, _ = make(tmp_path, RECOVERY.format(n=1), waypoints=[(1, 0, 0), (2, 0, 0)])
    plain.tick_once()
    robot2.current.fail(FailureReason.STUCK)
    plain.tick_once()
    robot2.current.succeed()
    plain.tick_once()
    robot2.current.fail(FailureReason.STUCK)
    plain.tick_once()
    assert plain.status == Status.FAILURE and ctx2.recoveries == 1     # pure Nav2: one recovery for the whole run


def test_follow_coverage_passes_over_a_waypoint_that_keeps_failing(tmp_path):
    tree = RECOVERY.format(n=3).replace("- FollowCoverage", "- FollowCoverage: {skip_after_failures: 2}")
    root, robot, server, ctx, clock = make(tmp_path, tree, waypoints=[(1, 0, 0), (2, 0, 0)])
    root.tick_once()
    robot.current.fail(FailureReason.STUCK)                 # 1st failure: recover and retry the same waypoint
    root.tick_once()
    assert robot.current.goal == Pose2D(1, 0, 0) and ctx.recoveries == 1
    robot.current.fail(FailureReason.STUCK)                 # 2nd failure: pass it over
    root.tick_once()
    assert robot.current.goal == Pose2D(2, 0, 0) and ctx.recoveries == 1
    robot.current.succeed()
    root.tick_once()
    assert root.status == Status.SUCCESS
    assert any("skipped waypoint 0 after 2 failures" in text for _, text in ctx.events)


def test_follow_coverage_never_skips_for_a_robot_that_is_out(tmp_path):
    tree = "root: {FollowCoverage: {skip_after_failures: 1}}"
    root, robot, server, ctx, clock = make(tmp_path, tree)
    root.tick_once()
    robot.dead = FailureReason.BUMPED
    robot.current.fail(FailureReason.BUMPED)
    root.tick_once()
    assert root.status == Status.FAILURE and ctx.last_failure is FailureReason.BUMPED


class GoTo(NavigationAction):
    """A node written only as goal() over the navigation base (not registered)."""

    halted = 0

    def goal(self):
        return Pose2D(4, 0, 0)

    def on_halted(self):
        self.halted += 1


class Interrupt(py_trees.behaviour.Behaviour):
    """FAILURE until raised, then RUNNING: a higher-priority branch taking over."""

    raised = False

    def update(self):
        return Status.RUNNING if self.raised else Status.FAILURE


def test_a_new_navigation_node_gets_cancel_on_halt_for_free(tmp_path):
    _, robot, _, ctx, clock = make(tmp_path, "root: AlwaysSuccess")
    go = GoTo("GoTo", ctx)
    interrupt = Interrupt("Interrupt")
    root = py_trees.composites.Selector("Root", memory=False, children=[interrupt, go])
    root.tick_once()
    first = robot.current
    assert go.status == Status.RUNNING and first.goal == Pose2D(4, 0, 0)
    root.tick_once()
    assert len(robot.handles) == 1 and first.status is NavStatus.RUNNING    # polled, not re-sent
    interrupt.raised = True                                                  # the higher priority takes over
    root.tick_once()
    assert first.status is NavStatus.CANCELLED and go.handle is None and go.halted == 1
    go.stop(Status.INVALID)                                                  # no goal out: nothing to cancel
    assert go.halted == 1
    robot.current.succeed()
    assert go.update() == Status.RUNNING and robot.current is not first     # a fresh goal after the halt
    robot.current.succeed()
    assert go.update() == Status.SUCCESS and go.handle is None


def test_navigation_base_maps_outcomes_to_hooks(tmp_path):
    _, robot, _, ctx, _ = make(tmp_path, "root: AlwaysSuccess")
    go = GoTo("GoTo", ctx)
    go.initialise()
    assert go.update() == Status.RUNNING
    robot.current.fail(FailureReason.STUCK)
    assert go.update() == Status.FAILURE and go.handle is None
    assert go.update() == Status.RUNNING
    robot.stop()                                                             # cancelled from outside the node
    assert go.update() == Status.FAILURE and go.halted == 0


def test_follow_coverage_asks_the_waypoint_manager_which_waypoints_to_pass_over(tmp_path):
    tree = "root: {FollowCoverage: {skip_after_failures: 1}}"
    root, robot, server, ctx, clock = make(tmp_path, tree)
    root.tick_once()
    robot.current.fail(FailureReason.UNREACHABLE)
    root.tick_once()
    robot.current.fail(FailureReason.STUCK)
    root.tick_once()
    assert robot.current.goal == Pose2D(3, 0, 0)
    assert [(s.index, s.why.value) for s in ctx.waypoints.skips] == [(0, "unreachable"), (1, "failing")]
    assert [text for _, text in ctx.events] == ["skipped unreachable waypoint 0",
                                                "skipped waypoint 1 after 1 failures (stuck)"]


def test_register_checks_the_constructor_against_the_declared_params():
    class WrongKeywords(py_trees.behaviour.Behaviour):
        """Declares one param, takes another."""

        PARAMS = {"speed": Param("float", 1.0)}

        def __init__(self, name, ctx, velocity=1.0):
            super().__init__(name)

    class WrongDefault(py_trees.behaviour.Behaviour):
        """Defaults disagree."""

        PARAMS = {"speed": Param("float", 1.0)}

        def __init__(self, name, ctx, speed=2.0):
            super().__init__(name)

    class NoChildren(py_trees.composites.Composite):
        """A composite that forgot its children."""

        def __init__(self, name, ctx):
            super().__init__(name)

    for cls, match in ((WrongKeywords, "differ from PARAMS"), (WrongDefault, "default of speed"),
                       (NoChildren, "must start with")):
        category = "composite" if cls is NoChildren else "action"
        with pytest.raises(TypeError, match=match):
            register(f"Test{cls.__name__}", category)(cls)
        assert f"Test{cls.__name__}" not in node_types()


def test_every_registered_node_documents_itself_from_its_class():
    for spec in node_types().values():
        assert spec.doc and "\n" not in spec.doc, spec.type
        assert spec.params == getattr(spec.cls, "PARAMS", {}), spec.type
