"""The waypoint manager FSM (paper sec. II-C): global path order, priority insertion at a bounded rate, resume."""

from __future__ import annotations

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from live_bt.executive.waypoint_manager import (
    Skip,
    SkipPolicy,
    SkipReason,
    WaypointManager,
    WaypointState,
)
from live_bt.geometry import Pose2D
from live_bt.robot import FailureReason
from live_bt.team.port import PriorityWaypoint

PATH = [Pose2D(float(i), 0.0) for i in range(5)]


def test_idle_until_a_path_then_following_to_done():
    wpm = WaypointManager(10.0)
    assert wpm.state is WaypointState.IDLE and wpm.current_goal() is None
    assert not wpm.ready_for_priority(0.0)                  # nothing to resume: no priority yet
    wpm.set_path(PATH, version=3)
    assert wpm.state is WaypointState.FOLLOWING and wpm.plan_version == 3
    got = [wpm.current_goal()]
    while (nxt := wpm.reached()) is not None:
        got.append(nxt)
    assert got == PATH and wpm.done and wpm.remaining == 0
    assert wpm.history == [("global", i) for i in range(5)]
    assert not wpm.ready_for_priority(100.0)                # done: no more detours


def test_priority_inserted_then_resume_where_it_left_off():
    wpm = WaypointManager(10.0)
    wpm.set_path(PATH)
    wpm.reached()
    wpm.reached()                                           # heading for waypoint 2
    assert wpm.offer(PriorityWaypoint("r1", Pose2D(9, 9)), now=5.0)
    assert wpm.state is WaypointState.PRIORITY and wpm.current_goal() == Pose2D(9, 9)
    assert wpm.current_global() == PATH[2]                  # kept for the resume
    assert wpm.priority_done().region_id == "r1"
    assert wpm.state is WaypointState.FOLLOWING and wpm.current_goal() == PATH[2]


def test_rate_limit_counts_from_the_last_insertion():
    wpm = WaypointManager(30.0)
    wpm.set_path(PATH)
    assert wpm.offer(PriorityWaypoint("a", Pose2D(1, 1)), 0.0)
    wpm.priority_done()
    assert not wpm.offer(PriorityWaypoint("b", Pose2D(1, 1)), 29.9)
    assert wpm.offer(PriorityWaypoint("c", Pose2D(1, 1)), 30.0)
    assert wpm.priority_count == 2
    assert not wpm.offer(None, 100.0)


@settings(max_examples=60, deadline=None)
@given(interval=st.floats(0.5, 50.0), offers=st.lists(st.floats(0.0, 300.0), min_size=1, max_size=60))
def test_never_more_than_one_priority_per_interval(interval, offers):
    wpm = WaypointManager(interval)
    wpm.set_path(PATH)
    accepted = []
    for t in sorted(offers):
        if wpm.has_priority:
            wpm.priority_done()
        if wpm.offer(PriorityWaypoint("x", Pose2D(0, 0)), t):
            accepted.append(t)
    assert all(b - a >= interval - 1e-6 for a, b in zip(accepted, accepted[1:]))
    assert accepted and accepted[0] == min(offers)           # the first offer is always taken


def test_skip_observed_waypoints_but_never_the_last():
    seen = {1.0, 2.0, 4.0}
    wpm = WaypointManager(10.0, skip_observed=True, observed=lambda p: p.x in seen)
    wpm.set_path(PATH)
    assert wpm.current_goal() == PATH[0]
    assert wpm.reached() == PATH[3]
    assert wpm.skips == [Skip(1, SkipReason.OBSERVED), Skip(2, SkipReason.OBSERVED)]
    assert wpm.reached() == PATH[4]                         # the last one is kept even though it is observed
    assert wpm.reached() is None and wpm.done
    off = WaypointManager(10.0, skip_observed=False, observed=lambda p: True)
    off.set_path(PATH)
    assert off.reached() == PATH[1]


def test_unreachable_waypoint_passed_over_at_once_when_the_policy_allows():
    wpm = WaypointManager(10.0)
    wpm.set_path(PATH, 1)
    assert wpm.navigation_failed(FailureReason.UNREACHABLE, SkipPolicy(unreachable=False)) is None
    assert wpm.current_global() == PATH[0]                  # the failure stands: still heading there
    skip = wpm.navigation_failed(FailureReason.UNREACHABLE, SkipPolicy())
    assert skip == Skip(0, SkipReason.UNREACHABLE) and wpm.current_global() == PATH[1]
    assert wpm.history == [("global", 0)]                   # advanced as reached() does
    assert wpm.skip_count(SkipReason.UNREACHABLE) == 1 and wpm.skip_count(SkipReason.FAILING) == 0


def test_failing_waypoint_passed_over_after_n_failures_counted_per_plan():
    wpm = WaypointManager(10.0)
    policy = SkipPolicy(after_failures=2)
    wpm.set_path(PATH[:3], 1)
    assert wpm.navigation_failed(FailureReason.STUCK, policy) is None
    assert wpm.navigation_failed(FailureReason.STUCK, policy) == Skip(0, SkipReason.FAILING, 2)
    assert wpm.current_global() == PATH[1]
    assert wpm.navigation_failed(FailureReason.STUCK, policy) is None     # a new waypoint counts afresh
    wpm.set_path(PATH[:3], 2)                                              # replanned: counts start again
    assert wpm.navigation_failed(FailureReason.STUCK, policy) is None
    assert wpm.navigation_failed(FailureReason.STUCK, SkipPolicy(after_failures=0)) is None   # 0: never
    assert wpm.skip_count() == 1
    last = WaypointManager(10.0)
    last.set_path(PATH[:1], 1)
    assert last.navigation_failed(FailureReason.UNREACHABLE, SkipPolicy()).index == 0
    assert last.current_global() is None and last.done       # passing over the last waypoint ends the path


def test_replan_during_a_priority_visit_keeps_the_visit():
    wpm = WaypointManager(0.0)
    wpm.set_path(PATH, 1)
    wpm.offer(PriorityWaypoint("r", Pose2D(7, 7)), 0.0)
    wpm.set_path([Pose2D(-1, 0), Pose2D(-2, 0)], 2)
    assert wpm.has_priority and wpm.current_goal() == Pose2D(7, 7)
    wpm.priority_done()
    assert wpm.current_goal() == Pose2D(-1, 0)


def test_bad_interval_refused():
    with pytest.raises(ValueError, match="min_priority_interval"):
        WaypointManager(-1.0)
