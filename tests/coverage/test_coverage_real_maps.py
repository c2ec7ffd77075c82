"""The coverage planner on maps no one in this project drew: AHG_Apartment (AMRL) and Nav2's depot."""

from __future__ import annotations

import numpy as np

from live_bt.coverage import PlannerOptions, RobotSpec, oracle_plan, plan_coverage
from live_bt.coverage.grid import planning_grid
from live_bt.geometry import Pose2D
from live_bt.maps.convert import rasterize
from live_bt.maps.navgrid import NavGrid
from live_bt.maps.occupancy import load_ros_map
from live_bt.maps.vectormap import load_vectormap


def _team(grid, xy):
    ng = NavGrid(grid, 0.35)
    out = []
    for name, speed, radius, dx in (("a1", 0.5, 0.3, 0.0), ("hsr", 0.3, 0.25, 1.0)):
        r, c = ng.nearest_free_cell((xy[0] + dx, xy[1]))
        x, y = ng.cell_to_world(np.array([r]), np.array([c]))[0]
        out.append(RobotSpec(name, Pose2D(float(x), float(y)), speed, radius))
    return out


def _no_wall_crossing(plan, grid):
    pg = planning_grid(grid)
    for p in plan.plans.values():
        pts = np.concatenate([np.linspace(a, b, max(2, int(np.hypot(*(b - a)) / 0.02)))
                              for a, b in zip(p.path[:-1], p.path[1:])])
        rows, cols = pg.world_to_cell(pts)
        assert not pg.blocked[rows, cols].any()


def test_lidar_cpp_on_ahg_apartment(shared_data):
    grid = rasterize(load_vectormap(shared_data / "amrl_maps" / "AHG_Apartment.vectormap.txt"), 0.1)
    nav = (shared_data / "amrl_maps" / "AHG_Apartment.navigation.txt").read_text().splitlines()[0].split(",")
    team = _team(grid, (float(nav[1]), float(nav[2])))
    plan = plan_coverage(grid, team, "lidar_cpp", options=PlannerOptions(resolution=0.2))  # coarse: test speed
    assert plan.coverage >= 0.99
    assert all(len(p.waypoints) >= 5 for p in plan.plans.values())
    _no_wall_crossing(plan, grid)


def test_visual_cpp_and_oracle_on_the_depot(shared_data):
    grid = load_ros_map(shared_data / "nav2_maps" / "depot.yaml")
    h, w = grid.data.shape
    team = _team(grid, (w * grid.resolution / 2, h * grid.resolution / 2))
    plan = plan_coverage(grid, team, "visual_cpp")
    assert plan.coverage >= 0.95
    _no_wall_crossing(plan, grid)
    # two targets the visual plan must see: the oracle that views them is no longer than the plan
    oracle = oracle_plan(grid, team, [(3.0, 3.0), (25.0, 12.0)])
    assert oracle.coverage == 1.0
    assert 0 < oracle.total_length <= plan.total_length


def test_shipped_apartment_meets_the_coverage_goals():
    from live_bt.world.loader import load_world, shipped_world

    world = load_world(shipped_world("apartment"))
    grid = rasterize(world.map, 0.1)
    ic = world.initial_conditions[0]
    team = [RobotSpec("a1", ic["a1"], 0.5, 0.3), RobotSpec("hsr", ic["hsr"], 0.3, 0.25)]
    lidar = plan_coverage(grid, team, "lidar_cpp")
    visual = plan_coverage(grid, team, "visual_cpp")
    assert lidar.coverage >= 0.99 and visual.coverage >= 0.95
    # the paper's premise: the camera plan is much longer than the lidar plan
    assert visual.total_length > 1.3 * lidar.total_length
