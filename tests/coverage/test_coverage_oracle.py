"""The oracle: shortest team plan whose cameras view every target; exact for few targets, a lower bound."""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest

from live_bt.coverage import RobotSpec, oracle_plan, plan_coverage
from live_bt.coverage.geodesic import GeodesicGraph
from live_bt.coverage.grid import planning_grid
from live_bt.coverage.los import visible_cells
from live_bt.geometry import Pose2D
from live_bt.robot import CameraModel
from live_bt.testing.grids import box_map, grid, rooms_with_closet, two_rooms, wall


def _sees(pg, pose, target, max_range):
    """Target within range, in line of sight of the pose, and straight ahead."""
    d = math.hypot(target[0] - pose.x, target[1] - pose.y)
    sensor = np.array([[(pose.y - pg.origin[1]) / pg.resolution, (pose.x - pg.origin[0]) / pg.resolution]])
    vis = visible_cells(pg.blocked, sensor, max_range / pg.resolution)[0]
    (r,), (c,) = pg.world_to_cell([target])
    ahead = math.remainder(math.atan2(target[1] - pose.y, target[0] - pose.x) - pose.yaw, 2 * math.pi)
    return d <= max_range and (r * pg.shape[1] + c) in set(vis.tolist()) and abs(ahead) < 1e-6


def test_oracle_views_a_target_behind_a_wall_by_the_shortest_way():
    robots = [RobotSpec("hsr", Pose2D(1.0, 1.0), 0.3, 0.25, camera=CameraModel(max_range=2.0))]
    target = (9.0, 1.0)                       # right room, below the door; the wall hides it from the left
    plan = oracle_plan(two_rooms(), robots, [target])
    assert plan.coverage == 1.0
    (w,) = plan.plans["hsr"].waypoints
    pg = planning_grid(two_rooms())
    assert _sees(pg, w, target, 2.0)
    assert w.x > 6.0                          # it had to go through the door
    assert plan.total_length >= math.hypot(6.0 - 1.0, 3.0 - 1.0) + 0.5


def _brute_force(data, start_xy, targets, max_range):
    """min over viewing cells v1, v2 (both orders) of d(s, v1) + d(v1, v2) on the same planning graph."""
    g_ = grid(data)
    pg = planning_grid(g_)
    g = GeodesicGraph(pg.inflated_free(0.2), pg.resolution)
    (sr,), (sc,) = pg.world_to_cell([start_xy])
    views = []
    for t in targets:
        sensor = np.array([[(t[1]) / pg.resolution, (t[0]) / pg.resolution]])
        vis = visible_cells(pg.blocked, sensor, max(0.0, max_range - pg.resolution) / pg.resolution)[0]
        nodes = g.node_of.ravel()[vis]
        views.append(nodes[nodes >= 0])
    ds, _ = g.distances([g.node_of[sr, sc]])
    best = math.inf
    for a, b in itertools.permutations(range(2)):
        dv, _ = g.distances(views[a], views[b])
        best = min(best, float((ds[0, views[a]][:, None] + dv).min()))
    return best


def test_oracle_is_exact_on_a_small_map():
    data = box_map(5.0, 3.0)
    wall(data, 2.5, 0.0, 2.6, 1.8)
    targets = [(4.2, 0.5), (1.0, 2.5)]
    robots = [RobotSpec("r", Pose2D(0.6, 0.6), 0.5, 0.2, camera=CameraModel(max_range=1.0))]
    plan = oracle_plan(grid(data), robots, targets)
    # the reported length is the smoothed path, never longer than the grid-exact optimum
    exact = _brute_force(data, (0.6, 0.6), targets, 1.0)
    assert plan.total_length <= exact + 1e-6
    assert plan.total_length >= 0.85 * exact
    pg = planning_grid(grid(data))
    wps = plan.plans["r"].waypoints
    assert len(wps) == 2
    assert all(any(_sees(pg, w, t, 1.0) for w in wps) for t in targets)


def test_oracle_is_a_lower_bound_on_a_plan_that_views_everything():
    robots = [RobotSpec("a1", Pose2D(1.0, 1.0), 0.5, 0.25), RobotSpec("hsr", Pose2D(11.0, 5.0), 0.3, 0.25)]
    targets = [(2.0, 5.0), (10.0, 1.0)]
    oracle = oracle_plan(two_rooms(), robots, targets)
    visual = plan_coverage(two_rooms(), robots, "visual_cpp")
    assert oracle.coverage == 1.0
    assert oracle.total_length <= visual.total_length
    mk = oracle_plan(two_rooms(), robots, targets, objective="makespan")
    assert mk.makespan <= oracle.makespan + 1e-9


def test_target_in_a_sealed_room_is_unreachable():
    robots = [RobotSpec("a1", Pose2D(3.0, 1.0), 0.5, 0.25)]
    plan = oracle_plan(rooms_with_closet(), robots, [(0.8, 5.2), (9.0, 3.0)])
    assert plan.coverage == pytest.approx(0.5)
    assert plan.unreachable == pytest.approx(np.array([[0.8, 5.2]]))
    assert len(plan.plans["a1"].waypoints) == 1


def test_many_targets_all_viewed():
    robots = [RobotSpec("a1", Pose2D(1.0, 1.0), 0.5, 0.25), RobotSpec("hsr", Pose2D(11.0, 5.0), 0.3, 0.25)]
    targets = [(2.0, 5.0), (10.0, 1.0), (4.0, 2.0), (8.0, 5.0), (11.0, 3.0), (0.5, 3.0)]
    plan = oracle_plan(two_rooms(), robots, targets, seed=2)
    pg = planning_grid(two_rooms())
    wps = [w for p in plan.plans.values() for w in p.waypoints]
    assert len(wps) == len(targets)
    assert all(any(_sees(pg, w, t, 4.0) for w in wps) for t in targets)
