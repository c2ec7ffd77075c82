"""The planner's compiled kernels against plain references: the camera fan, the Dial search, the set cover's CSR
input, the open-path rotation, the gap-filling seeds, and graphs shared by radii with one inflated map."""

from __future__ import annotations

import math

import numpy as np
from scipy import ndimage
from scipy.sparse.csgraph import dijkstra

from live_bt.coverage.geodesic import GeodesicGraph
from live_bt.coverage.grid import planning_grid
from live_bt.coverage.los import split_sets, visible_cells, visible_cells_at_centres, visible_sector_cells
from live_bt.coverage.problem import build_problem, leg_tables
from live_bt.coverage.routing import _best_open_path
from live_bt.coverage.set_cover import greedy_set_cover
from live_bt.coverage.team import RobotSpec
from live_bt.coverage.viewpoints import sample_positions
from live_bt.geometry import Pose2D
from live_bt.testing.grids import two_rooms


def _sector_reference(blocked, r0, c0, heading, half, depth, n_rays):
    """One triangle by marching each ray from the cell centre in half-cell steps (the kernel's definition)."""
    h, w = blocked.shape
    rs, cs = r0 + 0.5, c0 + 0.5
    ch, sh, tan_half = math.cos(heading), math.sin(heading), math.tan(half)
    steps = int(depth / math.cos(half) * 2.0) + 1
    seen: list[int] = []
    for a in range(n_rays):
        off = -half + 2.0 * half * a / (n_rays - 1)
        th, reach = heading + off, depth / math.cos(off)
        for i in range(steps + 1):
            if 0.5 * i > reach:
                break
            ri, ci = int(math.floor(rs + math.sin(th) * 0.5 * i)), int(math.floor(cs + math.cos(th) * 0.5 * i))
            if not (0 <= ri < h and 0 <= ci < w) or blocked[ri, ci]:
                break
            yr, xc = ri - r0, ci - c0
            along, lat = xc * ch + yr * sh, -xc * sh + yr * ch
            idx = ri * w + ci
            if along <= depth and abs(lat) <= along * tan_half + 1e-9 and idx not in seen:
                seen.append(idx)
    return seen


def test_camera_fan_gives_the_marched_rays_cells_in_their_order():
    pg = planning_grid(two_rooms())
    rng = np.random.default_rng(3)
    free = np.argwhere(pg.free)
    cells = free[rng.choice(len(free), 12, replace=False)]
    heads = np.array([-2.9, -1.0, 0.0, 0.4, math.pi / 2, 2.5])
    hfov, depth = 1.2, 25.0
    sets = split_sets(visible_sector_cells(pg.blocked, cells, heads, hfov, depth))
    side = depth / math.cos(hfov / 2)
    n_rays = max(8, int(math.ceil(hfov * (side + 1.0) * 1.5)))
    assert len(sets) == len(cells) * len(heads)
    for s, (r, c) in enumerate(cells):
        for k, th in enumerate(heads):
            want = _sector_reference(pg.blocked, int(r), int(c), float(th), hfov / 2, depth, n_rays)
            assert sets[s * len(heads) + k].tolist() == want
    assert any(len(x) > 50 for x in sets)


def test_disc_fan_gives_the_cells_visible_cells_marches_in_their_order():
    pg = planning_grid(two_rooms())
    free = np.argwhere(pg.free)
    for radius in (3.0, 7.5, 15.0, 22.3):      # whole and half radii put ray ends exactly on the circle
        want = visible_cells(pg.blocked, free + 0.5, radius)
        got = visible_cells_at_centres(pg.blocked, free, radius)
        assert all(np.array_equal(a, b) for a, b in zip(got, want)) and len(got) == len(want)
        assert max(len(a) for a in got) > 2.5 * radius ** 2


def test_dial_distances_equal_scipy_dijkstra_and_trees_are_shortest():
    pg = planning_grid(two_rooms())
    g = GeodesicGraph(pg.inflated_free(0.2), pg.resolution)
    rng = np.random.default_rng(0)
    sources = rng.choice(g.n, 6, replace=False)
    targets = rng.choice(g.n, 40, replace=False)
    d, trees = g.distances(sources, targets)
    src, dst, _ = g.edges()
    steps = np.hypot(g.rows[src] - g.rows[dst], g.cols[src] - g.cols[dst])
    units = np.where(steps > 1.0, 99.0, 70.0) * (pg.resolution / 70.0)   # the kernel's integer steps
    from scipy.sparse import csr_matrix
    ref = dijkstra(csr_matrix((units, (src, dst)), shape=(g.n, g.n)), indices=sources)[:, targets]
    assert np.allclose(d, ref, rtol=0, atol=1e-9)
    assert np.isfinite(d).sum() > 100
    for i, s in enumerate(sources):   # the tree's path to each target is a shortest path through free cells
        for j, t in enumerate(targets):
            if not np.isfinite(d[i, j]):
                continue
            cells = g.tree_path(trees[i], int(t))
            assert g.node_of[cells[0, 0], cells[0, 1]] == s and g.node_of[cells[-1, 0], cells[-1, 1]] == t
            assert g.mask[cells[:, 0], cells[:, 1]].all()
            step = np.abs(np.diff(cells, axis=0)).sum(axis=1)
            assert np.all((step == 1) | (step == 2))
            length = (np.where(step == 2, 99, 70).sum()) * pg.resolution / 70.0
            assert math.isclose(length, d[i, j], abs_tol=1e-9)


def test_set_cover_takes_csr_and_lists_alike():
    rng = np.random.default_rng(5)
    sets = [np.unique(rng.integers(0, 400, size=rng.integers(0, 60))) for _ in range(80)]
    universe = np.zeros(400, dtype=bool)
    universe[rng.choice(400, 300, replace=False)] = True
    indptr = np.concatenate([[0], np.cumsum([len(s) for s in sets])])
    csr = (indptr, np.concatenate(sets).astype(np.int32))
    for goal, gain in ((1.0, 1), (0.9, 3)):
        want = greedy_set_cover(sets, universe, goal=goal, min_gain=gain)
        assert want and greedy_set_cover(csr, universe, goal=goal, min_gain=gain) == want


def _open_path_reference(tour, start, cost):
    n = len(tour)
    edge = cost[tour, np.roll(tour, -1)]
    total = edge.sum()
    best, best_path = np.inf, list(tour)
    for i in range(n):
        length = total - edge[i]
        first, last = tour[(i + 1) % n], tour[i]
        for entry, order in ((first, np.roll(tour, -(i + 1))), (last, np.roll(tour, -(i + 1))[::-1])):
            if start[entry] + length < best:
                best, best_path = start[entry] + length, list(order)
    return best_path


def test_open_path_rotation_is_the_first_least_of_the_loop():
    rng = np.random.default_rng(2)
    for n in (1, 2, 5, 17):
        pts = rng.uniform(0, 10, size=(n, 2))
        cost = np.round(np.hypot(*(pts[:, None] - pts[None, :]).transpose(2, 0, 1)))  # rounded: ties happen
        start = np.round(rng.uniform(0, 10, size=n))
        tour = rng.permutation(n)
        assert _best_open_path(tour, start, cost) == _open_path_reference(tour, start, cost)
    assert _best_open_path(np.arange(3), np.full(3, np.inf), np.ones((3, 3))) == [0, 1, 2]


def _sample_reference(region, s, rng, gap):
    """sample_positions with a full distance transform before every gap-filling seed."""
    h, w = region.shape
    off = rng.uniform(0.0, s, size=2)
    seeds = np.zeros_like(region, dtype=bool)
    for step in (s, s / 2, s / 4):
        step = max(1.0, step)
        rr = np.arange(off[0] % step, h, step).astype(np.int64)
        cc = np.arange(off[1] % step, w, step).astype(np.int64)
        gr, gc = np.meshgrid(rr, cc, indexing="ij")
        ok = region[gr, gc]
        if seeds.any():
            ok &= ndimage.distance_transform_edt(~seeds)[gr, gc] > gap
        seeds[gr[ok], gc[ok]] = True
    lattice = int(seeds.sum())
    for _ in range(20):
        dist = ndimage.distance_transform_edt(~seeds) if seeds.any() else np.full(region.shape, np.inf)
        dist = np.where(region, dist, -1.0)
        k = int(np.argmax(dist))
        if dist.flat[k] <= gap:
            break
        seeds.flat[k] = True
    return np.argwhere(seeds), lattice


def test_gap_filling_adds_the_seeds_a_full_transform_each_time_would():
    region = np.zeros((60, 80), dtype=bool)
    region[5:55, 5:20] = True
    region[30:33, 20:75] = True            # a corridor and a room the lattice misses
    region[10:14, 60:75] = True
    for gap in (2.0, 3.0):
        got = sample_positions(region, 16.0, np.random.default_rng(1), max_gap_cells=gap)
        want, lattice = _sample_reference(region, 16.0, np.random.default_rng(1), gap)
        assert np.array_equal(got, want)
        assert len(got) > lattice           # the filling added seeds


def test_radii_with_one_inflated_map_share_a_graph_and_its_tables():
    grid = two_rooms()
    pg = planning_grid(grid)
    radii = np.round(np.arange(0.20, 0.40, 0.005), 4)
    pairs = [(float(a), float(b)) for a, b in zip(radii, radii[1:])
             if np.array_equal(pg.inflated_free(a), pg.inflated_free(b))]
    assert pairs                                  # a slightly wider footprint inflating the same cells
    a, b = pairs[0]
    team = [RobotSpec(name="a", start=Pose2D(3.0, 1.0, 0.0), speed=0.5, footprint_radius=a),
            RobotSpec(name="b", start=Pose2D(3.5, 1.5, 0.0), speed=0.4, footprint_radius=b)]
    prob = build_problem(grid, team)
    assert prob.graph_of(team[0]) is prob.graph_of(team[1])
    cells = np.argwhere(prob.viewpoint_region())[::97]
    tables = leg_tables(prob, cells)
    single = build_problem(grid, [team[0]])
    alone = leg_tables(single, cells)["a"]
    assert np.array_equal(tables["a"].costs, alone.costs) and np.array_equal(tables["a"].start_costs,
                                                                               alone.start_costs)
    assert np.isfinite(tables["b"].start_costs).sum() > 10
