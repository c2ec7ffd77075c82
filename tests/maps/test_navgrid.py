"""NavGrid: inflation, A* against a scipy csgraph reference, snapping, unreachable goals, distance fields."""

from __future__ import annotations

import math
from types import SimpleNamespace

import numpy as np
import pytest
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import dijkstra

from live_bt.geometry import Pose2D
from live_bt.maps.navgrid import NavGrid, polyline_length


def make_grid(data: np.ndarray, res: float = 0.1, origin=(0.0, 0.0)):
    """An OccupancyGrid-like object (the contract's attributes) for hand-made test grids."""
    return SimpleNamespace(data=np.asarray(data, dtype=np.int8), resolution=res, origin=Pose2D(*origin, 0.0))


def room(h=40, w=60):
    d = np.zeros((h, w), np.int8)
    d[0, :] = d[-1, :] = d[:, 0] = d[:, -1] = 100
    return d


def reference_distances(free: np.ndarray, src: tuple[int, int]) -> np.ndarray:
    """Brute-force 8-connected distances in cells (no corner cutting) with scipy's Dijkstra."""
    h, w = free.shape
    rows, cols, cost = [], [], []
    for dr in (-1, 0, 1):
        for dc in (-1, 0, 1):
            if dr == dc == 0:
                continue
            r, c = np.mgrid[0:h, 0:w]
            nr, nc = r + dr, c + dc
            ok = (nr >= 0) & (nr < h) & (nc >= 0) & (nc < w)
            ok[ok] &= free[r[ok], c[ok]] & free[nr[ok], nc[ok]]
            if dr and dc:
                side1 = np.zeros_like(ok)
                side2 = np.zeros_like(ok)
                side1[ok] = free[r[ok], nc[ok]]
                side2[ok] = free[nr[ok], c[ok]]
                ok &= side1 & side2
            rows.append((r[ok] * w + c[ok]).ravel())
            cols.append((nr[ok] * w + nc[ok]).ravel())
            cost.append(np.full(ok.sum(), math.hypot(dr, dc)))
    graph = coo_matrix((np.concatenate(cost), (np.concatenate(rows), np.concatenate(cols))), shape=(h * w, h * w))
    return dijkstra(graph.tocsr(), indices=src[0] * w + src[1]).reshape(h, w)


def test_inflation_keeps_robot_clear_of_walls():
    ng = NavGrid(make_grid(room()), inflation=0.25)
    # wall cells at row/col 0: cell centres closer than 0.25 m to the wall's edge are not free
    assert not ng.is_free((0.25, 2.0))   # centre 0.2 m from the wall edge at x = 0.1
    assert ng.is_free((0.45, 2.0))       # 0.4 m from it
    assert ng.is_free(np.array([[3.0, 2.0], [0.05, 0.05]])).tolist() == [True, False]
    assert not ng.is_free((-5.0, 2.0))   # outside the grid
    # every free cell has at least the inflation of clearance
    assert (ng.clearance[ng.free] >= 0.25).all()


def test_inflation_must_not_be_negative():
    with pytest.raises(ValueError, match="inflation"):
        NavGrid(make_grid(room()), inflation=-0.1)


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_astar_cost_matches_reference_dijkstra(seed):
    rng = np.random.default_rng(seed)
    d = room(30, 45)
    d[rng.random(d.shape) < 0.25] = 100
    ng = NavGrid(make_grid(d), inflation=0.0)
    free_cells = np.argwhere(ng.free)
    src = tuple(free_cells[rng.integers(len(free_cells))])
    ref = reference_distances(ng.free, src)
    field = ng.distance_field(ng.cell_to_world([src[0]], [src[1]])[0])
    assert np.allclose(np.where(np.isfinite(ref), ref, -1), np.where(np.isfinite(field), field / 0.1, -1))
    start = ng.cell_to_world([src[0]], [src[1]])[0]
    for _ in range(15):
        dst = free_cells[rng.integers(len(free_cells))]
        goal = ng.cell_to_world([dst[0]], [dst[1]])[0]
        path = ng.plan(start, goal, smooth=False)
        if not np.isfinite(ref[tuple(dst)]):
            assert path is None
            continue
        assert path is not None
        assert np.allclose(path[0], start) and np.allclose(path[-1], goal)
        assert polyline_length(path) == pytest.approx(ref[tuple(dst)] * 0.1, abs=1e-9)
        assert ng.is_free(path).all()


def test_smoothed_path_is_shorter_and_stays_in_free_space():
    d = room(60, 80)
    d[30, 0:60] = 100   # a wall with a gap on the right
    ng = NavGrid(make_grid(d), inflation=0.3)
    start, goal = (1.0, 1.0), (1.0, 5.0)
    raw = ng.plan(start, goal, smooth=False)
    smooth = ng.plan(start, goal)
    assert len(smooth) < len(raw)
    assert polyline_length(smooth) <= polyline_length(raw) + 1e-9
    # the detour goes round the wall end at x = 6.0 (plus inflation)
    assert smooth[:, 0].max() > 6.0 + 0.3
    # dense samples along every straight piece are free
    for a, b in zip(smooth[:-1], smooth[1:]):
        t = np.linspace(0, 1, 200)[:, None]
        assert ng.is_free(a + t * (b - a)).all()
    geodesic = ng.distance_field(goal)
    r, c = ng.world_to_cell(start)
    assert polyline_length(smooth) <= geodesic[r[0], c[0]] + 0.2


def test_goal_inside_obstacle_is_snapped_and_closed_room_is_unreachable():
    d = room(40, 60)
    d[10:20, 40:50] = 100                        # a solid block
    d[25:35, 5] = d[25:35, 15] = 100             # a closed box ...
    d[25, 5:16] = d[35, 5:16] = 100              # ... around cells rows 26-34, cols 6-14
    ng = NavGrid(make_grid(d), inflation=0.1)
    path = ng.plan((1.0, 1.0), (4.5, 1.5))       # goal inside the block
    assert path is not None
    assert ng.is_free(path[-1]) and np.hypot(*(path[-1] - (4.5, 1.5))) < 0.7
    assert ng.plan((1.0, 1.0), (1.0, 3.0)) is None   # inside the closed box
    assert not ng.reachable((1.0, 1.0), (1.0, 3.0))
    field = ng.distance_field((1.0, 1.0))
    assert np.isinf(field[30, 10]) and np.isinf(field[15, 45])
    assert field[ng.free].size and np.isfinite(field[5, 5])


def test_start_and_goal_in_same_cell_and_offset_origin():
    ng = NavGrid(make_grid(room(), res=0.05, origin=(-2.0, 3.0)), inflation=0.2)
    p = ng.plan((-1.0, 4.0), (-1.01, 4.01))
    assert p is not None and p.shape[1] == 2
    assert np.allclose(p[0], (-1.0, 4.0)) and np.allclose(p[-1], (-1.01, 4.01))
    r, c = ng.world_to_cell((-2.0 + 0.05 * 3.5, 3.0 + 0.05 * 7.5))
    assert (r[0], c[0]) == (7, 3)
    assert np.allclose(ng.cell_to_world([7], [3]), [[-2.0 + 0.175, 3.0 + 0.375]])


def test_soft_inflation_centres_path_in_a_doorway_and_keeps_off_walls():
    d = room(60, 80)
    d[30, 1:40] = 100
    d[30, 49:79] = 100           # a 0.8 m doorway: cells 40..48 (x 4.0-4.9)
    hard = NavGrid(make_grid(d), inflation=0.25)
    soft = NavGrid(make_grid(d), inflation=0.25, soft_margin=0.5, soft_weight=3.0)
    assert (soft.free == hard.free).all()
    start, goal = (1.0, 1.0), (7.0, 5.5)
    p_hard, p_soft = hard.plan(start, goal), soft.plan(start, goal)
    assert p_hard is not None and p_soft is not None
    # clearance along the path (sampled densely): the hard path grazes the jamb, the soft one keeps off it
    def min_clear(p):
        pts = np.vstack([a + np.linspace(0, 1, 50)[:, None] * (b - a) for a, b in zip(p[:-1], p[1:])])
        r, c = hard.world_to_cell(pts)
        return hard.clearance[r, c].min(), pts
    m_hard, _ = min_clear(p_hard)
    m_soft, pts = min_clear(p_soft)
    assert m_hard < 0.3 and m_soft > m_hard + 0.05
    assert soft.is_free(pts).all()
    # where it crosses the wall row (y = 3.0-3.1), it is near the doorway's centre x = 4.45
    at_door = pts[np.abs(pts[:, 1] - 3.05) < 0.06]
    assert len(at_door) and np.abs(at_door[:, 0] - 4.45).max() < 0.1
    assert polyline_length(p_soft) >= polyline_length(p_hard) - 1e-9


def test_rotated_grid_origin_is_refused():
    g = make_grid(room())
    g.origin = Pose2D(0.0, 0.0, 0.3)
    with pytest.raises(ValueError, match="axis-aligned"):
        NavGrid(g, 0.2)
