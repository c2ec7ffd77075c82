"""Seen-area queries behind ``waypoint_observed``: the planned sensor's layer, free cells only, within a radius."""

from __future__ import annotations

import numpy as np

from live_bt.geometry import Pose2D
from live_bt.maps.occupancy import OccupancyGrid
from live_bt.team.search_map import SearchMap
from live_bt.team.seen_area import area_seen, planned_layer


def test_area_seen_reads_the_layer_the_planner_covers_for():
    data = np.zeros((40, 40), dtype=np.int8)
    data[:, 20] = 100                                        # a wall at x = 2.0 m
    grid = OccupancyGrid(data, 0.1, Pose2D(0.0, 0.0, 0.0))
    sm = SearchMap(grid)
    sm.lidar_seen[:, :20] = True                            # the left half seen by a lidar
    lidar, camera = planned_layer(sm, "lidar_cpp"), planned_layer(sm, "visual_cpp")
    assert area_seen(lidar, grid, Pose2D(1.0, 2.0), 0.5, 0.9) and not area_seen(lidar, grid, Pose2D(3.0, 2.0), 0.5, 0.9)
    assert area_seen(lidar, grid, Pose2D(1.6, 2.0), 0.5, 0.9)     # the wall cells next to it do not count
    assert not area_seen(camera, grid, Pose2D(1.0, 2.0), 0.5, 0.9)


def test_an_area_without_free_cells_is_not_seen():
    grid = OccupancyGrid(np.full((10, 10), 100, dtype=np.int8), 0.1)
    assert not area_seen(np.ones((10, 10), dtype=bool), grid, Pose2D(0.5, 0.5), 0.3, 0.0)
