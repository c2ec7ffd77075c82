"""GridFrame: the one world <-> cell convention (row <-> y, col <-> x, centres at +0.5 cell) all grids share."""

import math

import numpy as np

from live_bt.coverage.grid import planning_grid
from live_bt.geometry import Pose2D
from live_bt.maps.grid_frame import GridFrame
from live_bt.maps.navgrid import NavGrid
from live_bt.maps.occupancy import OccupancyGrid
from live_bt.team.search_map import SearchMap


def test_convention_row_is_y_col_is_x_and_centres_at_half_cells():
    f = GridFrame((1.0, 2.0), 0.5, (4, 6))
    rows, cols = f.world_to_cell(np.array([[1.0, 2.0], [1.49, 2.0], [1.5, 2.0], [1.0, 2.6], [0.99, 1.99]]))
    assert rows.tolist() == [0, 0, 0, 1, -1]
    assert cols.tolist() == [0, 0, 1, 0, -1]
    np.testing.assert_allclose(f.cell_to_world(1, 2), [1.0 + 2.5 * 0.5, 2.0 + 1.5 * 0.5])
    assert f.in_bounds(np.array([0, 3, 4, -1]), np.array([5, 0, 0, 0])).tolist() == [True, True, False, False]


def test_round_trip_cell_centres_and_points():
    rng = np.random.default_rng(3)
    for yaw in (0.0, 0.7):
        f = GridFrame((-3.2, 4.1), 0.05, (50, 70), yaw)
        rows, cols = np.mgrid[0:50, 0:70]
        r2, c2 = f.world_to_cell(f.cell_to_world(rows, cols))
        assert (r2 == rows).all() and (c2 == cols).all()
        xy = f.to_world(rng.uniform(0, 2.5, size=(200, 2)))
        np.testing.assert_allclose(f.to_world(f.to_local(xy)), xy, atol=1e-12)
        r, c = f.world_to_cell(xy)
        assert (np.abs(f.to_local(f.cell_to_world(r, c)) - f.to_local(xy)) <= 0.5 * f.resolution + 1e-12).all()


def test_vectorised_over_any_leading_shape():
    f = GridFrame((0.0, 0.0), 0.1, (10, 10))
    xy = np.zeros((3, 4, 2)) + 0.25
    rows, cols = f.world_to_cell(xy)
    assert rows.shape == cols.shape == (3, 4) and (rows == 2).all()
    assert f.cell_to_world(rows, cols).shape == (3, 4, 2)
    np.testing.assert_allclose(f.to_cell_units(np.array([0.25, 0.35])), [2.5, 3.5])


def test_clipped_cells_flag_points_off_the_grid():
    f = GridFrame((0.0, 0.0), 1.0, (2, 3))
    rows, cols, ok = f.clipped_cells(np.array([[-1.0, 0.5], [2.5, 1.5], [9.0, 9.0]]))
    assert ok.tolist() == [False, True, False]
    assert rows.tolist() == [0, 1, 1] and cols.tolist() == [0, 2, 2]


def test_every_grid_delegates_to_the_same_frame():
    data = np.zeros((40, 60), dtype=np.int8)
    data[0], data[-1], data[:, 0], data[:, -1] = 100, 100, 100, 100
    grid = OccupancyGrid(data, 0.05, Pose2D(-1.3, 0.7, 0.0))
    frames = [grid.frame, NavGrid(grid, 0.1).frame, planning_grid(grid, 0.05).frame, SearchMap(grid).frame]
    assert all(f == frames[0] for f in frames)
    xy = np.random.default_rng(0).uniform([-1.5, 0.5], [2.0, 2.8], size=(300, 2))
    want = frames[0].world_to_cell(xy)
    for rows, cols in (grid.world_to_cell(xy), NavGrid(grid, 0.1).world_to_cell(xy),
                       planning_grid(grid, 0.05).world_to_cell(xy)):
        assert (rows == want[0]).all() and (cols == want[1]).all()
    rows, cols, ok = SearchMap(grid).world_to_cell(xy)
    assert (ok == grid.in_bounds(*want)).all()
    assert (rows[ok] == want[0][ok]).all() and (cols[ok] == want[1][ok]).all()


def test_rotated_occupancy_grid_uses_its_yaw():
    grid = OccupancyGrid(np.zeros((4, 4), dtype=np.int8), 1.0, Pose2D(0.0, 0.0, math.pi / 2))
    assert grid.world_to_cell((-0.5, 1.5)) == (0, 1)  # grid x runs along world +y
    np.testing.assert_allclose(grid.cell_to_world(0, 1), [-0.5, 1.5], atol=1e-12)
