"""plan_coverage / replan_coverage on small synthetic maps: coverage, valid paths, heterogeneity, bad input."""

from __future__ import annotations

import math

import numpy as np
import pytest

from live_bt.coverage import RobotSpec, baseline_plan, plan_coverage, replan_coverage
from live_bt.coverage.grid import planning_grid
from live_bt.errors import InputError
from live_bt.geometry import Pose2D
from live_bt.robot import LidarModel
from live_bt.testing.grids import rooms_with_closet, two_rooms


def team(speeds=(0.5, 0.3), starts=((1.0, 1.0), (1.0, 5.0))):
    names = ["a1", "hsr"]
    return [RobotSpec(n, Pose2D(x, y, 0.0), v, 0.25, LidarModel(costmap_half_width=2.0, costmap_forward=2.0))
            for n, v, (x, y) in zip(names, speeds, starts)]


@pytest.fixture(scope="module")
def lidar_plan():
    return plan_coverage(two_rooms(), team(), "lidar_cpp", seed=3)


def _check_paths(plan, grid, robots):
    pg = planning_grid(grid)
    for r in robots:
        p = plan.plans[r.name]
        assert p.path[0] == pytest.approx([r.start.x, r.start.y])
        assert p.length == pytest.approx(np.linalg.norm(np.diff(p.path, axis=0), axis=1).sum())
        # every waypoint lies on the path, in order, and the path never enters a wall cell
        dense = np.concatenate([np.linspace(a, b, max(2, int(np.hypot(*(b - a)) / 0.02)))
                                for a, b in zip(p.path[:-1], p.path[1:])]) if len(p.path) > 1 else p.path
        rows, cols = pg.world_to_cell(dense)
        assert not pg.blocked[rows, cols].any()
        last = 0
        for w in p.waypoints:
            k = np.nonzero(np.hypot(p.path[last:, 0] - w.x, p.path[last:, 1] - w.y) < 1e-6)[0]
            assert len(k), f"waypoint {w} not on the path after vertex {last}"
            last += int(k[0])


def test_lidar_cpp_covers_reachable_free_space_with_valid_paths(lidar_plan):
    plan = lidar_plan
    assert plan.coverage >= 0.99
    assert plan.setting == "lidar_cpp"
    assert all(p.waypoints for p in plan.plans.values())
    _check_paths(plan, two_rooms(), team())
    assert plan.total_length == pytest.approx(sum(p.length for p in plan.plans.values()))
    assert plan.makespan == pytest.approx(max(p.length / p.speed for p in plan.plans.values()))


def test_lidar_waypoint_heading_is_direction_of_travel(lidar_plan):
    for p in lidar_plan.plans.values():
        for w in p.waypoints:
            k = int(np.nonzero(np.hypot(p.path[:, 0] - w.x, p.path[:, 1] - w.y) < 1e-6)[0][0])
            if k == 0:
                continue
            d = p.path[k] - p.path[k - 1]
            assert math.remainder(w.yaw - math.atan2(d[1], d[0]), 2 * math.pi) == pytest.approx(0.0, abs=1e-6)


def test_visual_cpp_sweeps_with_the_camera_and_costs_more(lidar_plan):
    robots = team()
    plan = plan_coverage(two_rooms(), robots, "visual_cpp", seed=3)
    assert plan.coverage >= 0.95
    _check_paths(plan, two_rooms(), robots)
    yaws = np.array([w.yaw for p in plan.plans.values() for w in p.waypoints])
    # the camera looks in many directions, not only where the robot drives
    assert len(np.unique(np.round(yaws, 3))) >= 4
    assert plan.waypoint_count > lidar_plan.waypoint_count
    assert plan.total_length > lidar_plan.total_length


def test_faster_robot_gets_more_of_the_work():
    robots = team(speeds=(0.9, 0.3), starts=((3.0, 3.0), (3.0, 3.3)))
    plan = plan_coverage(two_rooms(), robots, "visual_cpp", seed=1)
    fast, slow = plan.plans["a1"].length, plan.plans["hsr"].length
    assert fast > 1.8 * slow
    base = baseline_plan(two_rooms(), robots, "visual_cpp")
    assert plan.makespan < base.makespan


def test_same_seed_same_plan():
    a = plan_coverage(two_rooms(), team(), "lidar_cpp", seed=5)
    b = plan_coverage(two_rooms(), team(), "lidar_cpp", seed=5)
    for n in a.plans:
        assert np.array_equal(a.plans[n].path, b.plans[n].path)


def test_sealed_room_is_reported_unreachable():
    plan = plan_coverage(rooms_with_closet(), team(starts=((1.0, 1.0), (4.0, 5.0))), "lidar_cpp")
    assert plan.coverage >= 0.99
    u = plan.unreachable
    inside = (u[:, 0] < 1.5) & (u[:, 1] > 4.5)
    assert inside.sum() * 0.01 > 1.0                   # the closet's floor (about 1.4 m^2) is listed
    assert any("no robot can reach" in n for n in plan.notes)


@pytest.mark.parametrize("bad, key", [
    (lambda: [], None),
    (lambda: [RobotSpec("a", Pose2D(1, 1), 0.0)], "speed"),
    (lambda: [RobotSpec("a", Pose2D(1, 1), -1.0)], "speed"),
    (lambda: [RobotSpec("a", Pose2D(6.05, 1.0), 0.5)], "start"),   # inside the dividing wall
    (lambda: [RobotSpec("a", Pose2D(40.0, 1.0), 0.5)], "start"),   # outside the map
    (lambda: [RobotSpec("a", Pose2D(1, 1), 0.5), RobotSpec("a", Pose2D(2, 1), 0.5)], "name"),
])
def test_bad_team_is_an_input_error(bad, key):
    with pytest.raises(InputError) as e:
        plan_coverage(two_rooms(), bad(), "lidar_cpp")
    if key:
        assert e.value.key == key


def test_unknown_setting_is_an_input_error():
    with pytest.raises(InputError, match="visual_cpp"):
        plan_coverage(two_rooms(), team(), "camera_cpp")


def test_start_beside_a_wall_is_snapped_not_refused():
    robots = [RobotSpec("a", Pose2D(0.15, 3.0), 0.5, 0.25)]
    plan = plan_coverage(two_rooms(), robots, "lidar_cpp")
    assert plan.coverage >= 0.99
    assert plan.plans["a"].path[0] == pytest.approx([0.15, 3.0])


def test_replan_over_unobserved_from_current_poses(lidar_plan):
    grid = two_rooms()
    observed = np.zeros(grid.data.shape, dtype=bool)
    observed[:, :60] = True                            # the left room has been seen
    plan = replan_coverage(grid, team(), {"hsr": Pose2D(3.0, 3.0)}, "lidar_cpp", observed)
    assert set(plan.plans) == {"hsr"}                  # a1 failed: hsr takes what is left
    wps = plan.plans["hsr"].waypoints
    assert wps and all(w.x > 5.0 for w in wps)         # nothing is planned in the seen room
    assert plan.coverage >= 0.99
    assert plan.plans["hsr"].path[0] == pytest.approx([3.0, 3.0])
    with pytest.raises(InputError):
        replan_coverage(grid, team(), {"spot": Pose2D(3.0, 3.0)}, "lidar_cpp")


def test_everything_observed_gives_empty_plans():
    grid = two_rooms()
    plan = plan_coverage(grid, team(), "lidar_cpp", observed=np.ones(grid.data.shape, bool))
    assert plan.total_length == 0.0 and plan.waypoint_count == 0


def test_baseline_splits_viewpoints_evenly():
    plan = baseline_plan(two_rooms(), team(), "lidar_cpp")
    counts = [len(p.waypoints) for p in plan.plans.values()]
    assert max(counts) - min(counts) <= 1 and sum(counts) >= 4
    _check_paths(plan, two_rooms(), team())
    assert 0.5 < plan.coverage <= 1.0


def test_three_robots_share_the_work():
    robots = team() + [RobotSpec("spot", Pose2D(11.0, 1.0), 0.4, 0.25,
                                 LidarModel(costmap_half_width=2.0, costmap_forward=2.0))]
    plan = plan_coverage(two_rooms(), robots, "lidar_cpp")
    assert plan.coverage >= 0.99
    assert all(len(p.waypoints) >= 1 for p in plan.plans.values())
    _check_paths(plan, two_rooms(), robots)


def test_replan_from_a_pose_drifted_into_a_wall_is_snapped():
    grid = two_rooms()
    with pytest.raises(InputError):
        plan_coverage(grid, [RobotSpec("hsr", Pose2D(6.05, 1.0), 0.3)], "lidar_cpp")
    plan = replan_coverage(grid, team(), {"hsr": Pose2D(6.05, 1.0)}, "lidar_cpp")
    assert plan.coverage >= 0.99
    assert any("moved to free space" in n for n in plan.notes)


def test_waypoints_are_free_for_the_robots_navigation(lidar_plan):
    from live_bt.maps.navgrid import NavGrid

    grid = two_rooms()
    for r in team():
        ng = NavGrid(grid, r.footprint_radius)
        p = lidar_plan.plans[r.name]
        assert all(ng.is_free((w.x, w.y)) for w in p.waypoints)
        prev = (r.start.x, r.start.y)
        for w in p.waypoints[:4]:
            assert ng.plan(prev, (w.x, w.y)) is not None
            prev = (w.x, w.y)


def test_observed_on_a_finer_map_is_pooled_and_shapes_are_checked():
    from live_bt.maps.occupancy import OccupancyGrid

    d = np.repeat(np.repeat(two_rooms().data, 2, axis=0), 2, axis=1)   # the same map at 0.05 m
    fine = OccupancyGrid(d, 0.05, Pose2D(0.0, 0.0, 0.0))
    observed = np.zeros(d.shape, dtype=bool)
    observed[:, :120] = True                                            # left room seen
    plan = plan_coverage(fine, team(), "lidar_cpp", observed=observed)
    assert plan.resolution == pytest.approx(0.1)
    assert all(w.x > 5.0 for p in plan.plans.values() for w in p.waypoints)
    with pytest.raises(InputError, match="observed|shape"):
        plan_coverage(fine, team(), "lidar_cpp", observed=np.zeros((3, 3), bool))


def test_rotated_map_origin_is_refused():
    from live_bt.maps.occupancy import OccupancyGrid

    g = OccupancyGrid(two_rooms().data, 0.1, Pose2D(0.0, 0.0, 0.3))
    with pytest.raises(InputError, match="rotated"):
        plan_coverage(g, team(), "lidar_cpp")


def test_pruning_drops_viewpoints_the_path_already_sweeps():
    from live_bt.coverage import PlannerOptions

    grid = two_rooms()
    full = plan_coverage(grid, team(), "lidar_cpp", options=PlannerOptions(prune=False))
    pruned = plan_coverage(grid, team(), "lidar_cpp")
    assert pruned.waypoint_count < full.waypoint_count
    assert pruned.total_length < full.total_length
    assert pruned.coverage >= 0.99
    # without the sweep the waypoints alone no longer cover it all: the path does the work
    assert pruned.waypoint_coverage < pruned.coverage


def test_failed_robots_unfinished_work_moves_to_the_survivor(lidar_plan):
    from live_bt.coverage.evaluate import covered_mask
    from live_bt.coverage.problem import build_problem
    from live_bt.coverage.team import RobotPlan

    grid = two_rooms()
    robots = team()
    prob = build_problem(grid, robots)
    a1, hsr = lidar_plan.plans["a1"], lidar_plan.plans["hsr"]
    done_a1 = RobotPlan(a1.waypoints[:1], a1.path[:2], 0.0)          # a1 fails after its first waypoint
    seen = covered_mask(prob, {"a1": done_a1, "hsr": hsr}, "lidar", sweep=False)
    left_of_a1 = covered_mask(prob, {"a1": a1}, "lidar", sweep=False) & ~seen & prob.target
    assert left_of_a1.sum() > 50                                      # a1 really left work undone
    last = hsr.waypoints[-1]
    plan = replan_coverage(grid, robots, {"hsr": last}, "lidar_cpp", observed=seen)
    assert set(plan.plans) == {"hsr"}
    now = covered_mask(prob, plan.plans, "lidar")
    assert (now & left_of_a1).sum() >= 0.99 * left_of_a1.sum()
