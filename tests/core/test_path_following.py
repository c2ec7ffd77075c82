"""The path-following pieces the A1's carrot planner and the sim's omnidirectional follower share."""

from __future__ import annotations

import math

import pytest

from live_bt.path_following import PolylineCursor, braking_turn_rate, inside_goal, stopping_speed


def test_cursor_merges_repeated_points_appends_the_end_and_measures_arc_length():
    line = PolylineCursor([(0.0, 0.0), (0.0, 0.0), (3.0, 0.0), (3.0, 4.0)], end=(3.0, 4.0))
    assert (line.xs, line.ys) == ([0.0, 3.0, 3.0], [0.0, 0.0, 4.0])
    assert line.cum == [0.0, 3.0, 7.0] and line.length == 7.0 and len(line) == 3
    line = PolylineCursor([(0.0, 0.0)], end=(1.0, 1.0))
    assert len(line) == 2 and line.length == pytest.approx(math.sqrt(2.0))
    empty = PolylineCursor()
    assert len(empty) == 0 and empty.length == 0.0


def test_project_gives_arc_length_and_cross_distance():
    line = PolylineCursor([(0.0, 0.0), (4.0, 0.0), (4.0, 4.0)])
    s, d = line.project(1.5, 0.5, lookahead=0.5)
    assert s == pytest.approx(1.5) and d == pytest.approx(0.5) and line.seg == 0
    s, d = line.project(4.3, 2.0, lookahead=0.5)
    assert s == pytest.approx(6.0) and d == pytest.approx(0.3) and line.seg == 1
    s, d = line.project(-1.0, 0.0, lookahead=0.5)               # before the start: clamped to the first vertex
    assert s == pytest.approx(4.0) and d == pytest.approx(5.0), "the segment never moves back"
    single = PolylineCursor([(1.0, 1.0)])
    assert single.project(4.0, 5.0, lookahead=0.5) == (0.0, 5.0)


def test_project_does_not_short_cut_a_path_that_comes_back():
    # a U: out along y = 0, back along y = 0.4; a robot at the start is nearer the return leg's end
    line = PolylineCursor([(0.0, 0.0), (10.0, 0.0), (10.0, 0.4), (0.0, 0.4)])
    s, _ = line.project(0.0, 0.3, lookahead=0.5)
    assert s == pytest.approx(0.0) and line.seg == 0
    line.seg = 2                                              # once on the return leg, it stays there
    s, d = line.project(1.0, 0.0, lookahead=0.5)
    assert s == pytest.approx(10.4 + 9.0) and d == pytest.approx(0.4)


def test_project_searches_only_a_window_ahead():
    # a far later part of the path passes right by the robot; the window (2 lookahead + 1 m) does not reach it
    line = PolylineCursor([(0.0, 0.0), (1.0, 0.0), (1.0, 20.0), (0.0, 20.0), (0.0, 0.5)])
    s, d = line.project(0.0, 0.4, lookahead=0.5)
    assert s == pytest.approx(0.0) and d == pytest.approx(0.4) and line.seg == 0


def test_point_at_interpolates_and_stops_at_the_end():
    line = PolylineCursor([(0.0, 0.0), (4.0, 0.0), (4.0, 4.0)])
    assert line.point_at(1.0) == pytest.approx((1.0, 0.0))
    assert line.point_at(5.5) == pytest.approx((4.0, 1.5))
    assert line.point_at(100.0) == (4.0, 4.0)
    line.project(4.0, 1.0, lookahead=0.5)
    assert line.point_at(6.0) == pytest.approx((4.0, 2.0))


def test_stopping_speed_and_braking_turn_rate():
    assert stopping_speed(10.0, 0.6, 1.0) == 0.6
    assert stopping_speed(0.02, 0.6, 1.0) == pytest.approx(0.2)
    assert stopping_speed(-1.0, 0.6, 1.0) == 0.0
    assert braking_turn_rate(0.1, 2.0, 1.0, 2.0) == pytest.approx(0.2)        # proportional
    assert braking_turn_rate(-3.0, 2.0, 1.0, 2.0) == -1.0                     # rate cap, sign kept
    assert braking_turn_rate(0.01, 50.0, 5.0, 2.0) == pytest.approx(0.2)      # can still stop at zero error


def test_inside_goal_hysteresis():
    assert not inside_goal(False, 0.2, 0.15) and inside_goal(False, 0.15, 0.15)
    assert inside_goal(True, 0.29, 0.15) and not inside_goal(True, 0.31, 0.15)
