"""Vector map <-> occupancy grid: rasterize (exact traversal, leak-proof walls) and wall extraction round trips."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.ndimage import label

from live_bt.geometry import Pose2D
from live_bt.maps.convert import burn_segments, extract_segments, rasterize, segment_cells
from live_bt.maps.occupancy import OccupancyGrid, load_ros_map
from live_bt.maps.raycast import RayCaster
from live_bt.maps.vectormap import VectorMap, load_vectormap

ROOM = np.array([[0, 0, 4, 0], [4, 0, 4, 3], [4, 3, 0, 3], [0, 3, 0, 0]], dtype=float)
EIGHT = np.ones((3, 3), dtype=bool)


def test_rasterize_square_room_frame_and_cells():
    g = rasterize(VectorMap(ROOM, "room"), 0.1, padding=0.5)
    assert g.origin == Pose2D(-0.5, -0.5, 0.0) and g.resolution == 0.1
    assert (g.width, g.height) == (50, 40)
    assert set(np.unique(g.data)) == {0, 100}
    # the wall y = 0 runs along the row of cells whose lower edge it is: cells (5, 5..45)
    r, c = g.world_to_cell(np.array([2.0, 0.0]))
    assert g.data[r, c] == 100
    assert g.data[g.world_to_cell(np.array([2.0, 1.5]))] == 0
    assert g.data[g.world_to_cell(np.array([-0.3, 1.5]))] == 0  # padding outside the room is free
    # every endpoint and midpoint of a wall is in a wall cell
    pts = np.vstack([ROOM[:, :2], ROOM[:, 2:], (ROOM[:, :2] + ROOM[:, 2:]) / 2])
    rows, cols = g.world_to_cell(pts)
    assert (g.data[rows, cols] == 100).all()


def test_segment_cells_is_the_exact_traversal():
    cells = segment_cells(np.array([0.5, 0.2]), np.array([3.5, 1.4]))  # crosses y = 1 at x = 2.5
    assert {tuple(c.tolist()) for c in cells} == {(0, 0), (1, 0), (2, 0), (2, 1), (3, 1)}
    # through the corner (2, 1): the cell one step along x keeps the chain 4-connected
    cells = segment_cells(np.array([0.5, 0.5]), np.array([3.5, 1.5]))
    assert {tuple(c.tolist()) for c in cells} == {(0, 0), (1, 0), (2, 0), (2, 1), (3, 1)}
    # through a corner: the 45 degree diagonal stays 4-connected
    cells = segment_cells(np.array([0.0, 0.0]), np.array([3.0, 3.0]))
    assert {(0, 0), (1, 1), (2, 2)} <= {tuple(c) for c in cells}
    assert len(cells) <= 7


def _clip(p0, p1, c, r):
    """Liang-Barsky: parameter interval of p0 -> p1 inside the closed unit square at (c, r), or None."""
    t0, t1 = 0.0, 1.0
    d = p1 - p0
    for k, lo in ((0, c), (1, r)):
        if abs(d[k]) < 1e-15:
            if not lo <= p0[k] <= lo + 1:
                return None
            continue
        ta, tb = (lo - p0[k]) / d[k], (lo + 1 - p0[k]) / d[k]
        t0, t1 = max(t0, min(ta, tb)), min(t1, max(ta, tb))
    return (t0, t1) if t0 <= t1 + 1e-12 else None


pt = st.floats(-4, 4, allow_nan=False).map(lambda v: round(v, 3))


@settings(max_examples=200, deadline=None)
@given(x0=pt, y0=pt, x1=pt, y1=pt)
def test_traversal_cells_are_exactly_the_cells_the_segment_crosses(x0, y0, x1, y1):
    """Every cell whose interior the segment passes through is marked; every marked cell touches it."""
    p0, p1 = np.array([x0, y0]), np.array([x1, y1])
    got = {tuple(c.tolist()) for c in segment_cells(p0, p1)}
    want = set()
    for c in range(int(np.floor(min(x0, x1))) - 1, int(np.floor(max(x0, x1))) + 2):
        for r in range(int(np.floor(min(y0, y1))) - 1, int(np.floor(max(y0, y1))) + 2):
            span = _clip(p0, p1, c, r)
            if span is None:
                continue
            m = p0 + (span[0] + span[1]) / 2 * (p1 - p0)
            if c + 1e-9 < m[0] < c + 1 - 1e-9 and r + 1e-9 < m[1] < r + 1 - 1e-9:
                want.add((c, r))
    assert not (want - got), want - got
    stray = {cell for cell in got - want if _clip(p0, p1, *cell) is None}  # marked but not even touched
    assert not stray, stray


@settings(max_examples=40, deadline=None)
@given(seed=st.integers(0, 2**31), res=st.sampled_from([0.05, 0.1, 0.25]))
def test_closed_rasterized_polygon_does_not_leak(seed, res):
    """An 8-connected flood from inside a rasterized closed polygon never reaches the outside."""
    rng = np.random.default_rng(seed)
    k = int(rng.integers(5, 10))
    # jittered angles: gaps under 0.6 pi, so the origin is inside and well over a cell diagonal from every edge
    ang = 2 * np.pi * (np.arange(k) + rng.uniform(-0.25, 0.25, k)) / k
    rad = rng.uniform(1.0, 3.0, k)
    pts = np.column_stack([rad * np.cos(ang), rad * np.sin(ang)])
    segs = np.hstack([pts, np.roll(pts, -1, axis=0)])
    g = rasterize(segs, res, padding=0.5)
    labels, _ = label(g.data == 0, structure=EIGHT)
    inside = labels[g.world_to_cell(np.array([0.0, 0.0]))]
    assert inside > 0 and labels[0, 0] > 0
    assert inside != labels[0, 0]


def test_burn_segments_ignores_parts_outside_and_uses_value():
    g = OccupancyGrid(np.zeros((10, 10), dtype=np.int8), 0.1)
    burn_segments(g, np.array([[-1.0, 0.55, 2.0, 0.55]]), value=-1)
    assert (g.data[5] == -1).all() and (g.data[:5] == 0).all() and (g.data[6:] == 0).all()


def test_extract_segments_of_a_block_is_its_centre_outline():
    data = np.zeros((10, 10), dtype=np.int8)
    data[2:5, 3:8] = 100  # rows 2..4, cols 3..7
    g = OccupancyGrid(data, 1.0, Pose2D(10.0, 20.0))
    segs = extract_segments(g).segments
    assert len(segs) == 4
    xs, ys = segs[:, [0, 2]], segs[:, [1, 3]]
    # outline through the centres of the boundary cells: x 3.5..7.5, y 2.5..4.5 in grid, shifted by origin
    assert set(np.round(xs.ravel(), 9)) == {13.5, 17.5} and set(np.round(ys.ravel(), 9)) == {22.5, 24.5}


def test_extract_segments_follows_a_rotated_origin():
    data = np.zeros((6, 6), dtype=np.int8)
    data[1:3, 1:4] = 100
    g = OccupancyGrid(data, 0.5, Pose2D(2.0, 1.0, np.pi / 2))
    segs = extract_segments(g).segments
    ends = np.round(np.vstack([segs[:, :2], segs[:, 2:]]), 9)
    want = np.round(g.cell_to_world(np.array([1, 1, 2, 2]), np.array([1, 3, 1, 3])), 9)
    assert {tuple(p) for p in ends} == {tuple(p) for p in want}


def test_rasterize_with_given_bounds_and_burn_into_rotated_grid():
    g = rasterize(ROOM, 0.5, padding=0.0, bounds=(-2.0, -2.0, 6.0, 5.0))
    assert g.origin == Pose2D(-2.0, -2.0) and g.shape == (14, 16)
    assert g.data[g.world_to_cell(np.array([1.0, 0.0]))] == 100
    rot = OccupancyGrid(np.zeros((8, 8), dtype=np.int8), 0.5, Pose2D(0.0, 0.0, np.pi / 2))
    burn_segments(rot, np.array([[-0.25, 0.1, -0.25, 3.9]]))  # along the grid's x axis, world +y
    rows, cols = np.nonzero(rot.data)
    assert set(rows.tolist()) == {0} and set(cols.tolist()) == set(range(8))


def test_extract_segments_thin_wall_becomes_its_centre_line():
    data = np.zeros((5, 12), dtype=np.int8)
    data[2, 1:11] = 100
    segs = extract_segments(OccupancyGrid(data, 0.1)).segments
    assert np.allclose(segs[:, [1, 3]], 0.25)  # row 2 centre
    assert np.isclose(segs[:, [0, 2]].min(), 0.15) and np.isclose(segs[:, [0, 2]].max(), 1.05)


def test_extract_segments_joins_diagonal_cells():
    data = np.eye(6, dtype=np.int8) * 100  # an 8-connected one-cell diagonal wall
    segs = extract_segments(OccupancyGrid(data, 1.0)).segments
    r, i = RayCaster(segs).cast(0.5, 5.5, [-np.pi / 4], 0.0, 20.0)  # beam across the diagonal
    assert i[0] >= 0 and r[0] == pytest.approx(np.hypot(2.5, 2.5), abs=0.75)


def test_extract_empty_and_unknown_cells():
    g = OccupancyGrid(np.full((4, 4), -1, dtype=np.int8), 0.1)
    assert len(extract_segments(g)) == 0


def _point_segment_distance(pts: np.ndarray, segs: np.ndarray) -> np.ndarray:
    """Distance of every point (K, 2) to the nearest segment."""
    a, e = segs[None, :, :2], segs[None, :, 2:] - segs[None, :, :2]
    rel = pts[:, None, :] - a
    u = np.clip((rel * e).sum(-1) / np.maximum((e * e).sum(-1), 1e-300), 0, 1)
    return np.linalg.norm(rel - u[..., None] * e, axis=-1).min(axis=1)


def _round_trip(segs: np.ndarray, res: float, rng: np.random.Generator, n_poses: int = 150):
    """Range error in cells (beams that hit a wall), and the extracted hit points, rasterized-then-extracted."""
    g = rasterize(segs, res)
    back = extract_segments(g).segments
    free = np.argwhere(g.data == 0)
    pick = free[rng.choice(len(free), n_poses)]
    xy = g.cell_to_world(pick[:, 0], pick[:, 1])
    poses = np.column_stack([xy, np.zeros(n_poses)])
    angles = rng.uniform(-np.pi, np.pi, 120)
    r0, i0 = RayCaster(segs).cast_scans(poses, angles, 0.0, 15.0)
    r1, i1 = RayCaster(back).cast_scans(poses, angles, 0.0, 15.0)
    hit = i0 >= 0
    ends = np.stack([xy[:, None, 0] + r1 * np.cos(angles), xy[:, None, 1] + r1 * np.sin(angles)], axis=-1)
    return np.abs(r0 - r1)[hit] / res, ends[i1 >= 0]


@pytest.mark.parametrize("name, res", [("Joydeepb-Home", 0.05), ("AHG_Apartment", 0.1)])
def test_round_trip_ranges_agree_within_a_cell_on_real_maps(shared_data, name, res):
    """Most beams agree within a cell; the rest clip a wall's end (shifted by up to half a cell) or pass a
    gap narrower than a cell that rasterizing closed. Every extracted wall a beam meets is within a cell
    and a half of an original wall."""
    segs = load_vectormap(shared_data / "amrl_maps" / f"{name}.vectormap.txt").segments
    err, ends = _round_trip(segs, res, np.random.default_rng(5))
    assert len(err) > 5000
    assert np.median(err) < 0.5
    assert np.mean(err <= 1.0) > 0.9
    assert np.mean(err <= 2.0) > 0.95
    assert np.mean(_point_segment_distance(ends, segs) <= 1.5 * res) > 0.995


@settings(max_examples=15, deadline=None)
@given(seed=st.integers(0, 2**31))
def test_round_trip_on_random_maps(seed):
    rng = np.random.default_rng(seed)
    walls = np.vstack([ROOM * 2.0, rng.uniform(0.5, 5.5, (6, 4))])  # a room with random inner walls
    err, _ = _round_trip(walls, 0.1, rng, n_poses=60)
    assert np.median(err) < 0.75
    assert np.mean(err <= 1.5) > 0.85


@pytest.mark.parametrize("name", ["depot", "tb3_sandbox"])
def test_extracted_walls_of_nav2_maps_stop_rays_at_occupied_cells(shared_data, name):
    g = load_ros_map(shared_data / "nav2_maps" / f"{name}.yaml")
    segs = extract_segments(g, name=name).segments
    assert len(segs) > 50
    rng = np.random.default_rng(2)
    free = np.argwhere(g.free)
    pick = free[rng.choice(len(free), 40)]
    xy = g.cell_to_world(pick[:, 0], pick[:, 1])
    angles = np.linspace(-np.pi, np.pi, 90, endpoint=False)
    R, I = RayCaster(segs).cast_scans(np.column_stack([xy, np.zeros(40)]), angles, 0.0, 50.0)
    hit = I >= 0
    assert hit.mean() > 0.5
    ends = np.stack([xy[:, None, 0] + R * np.cos(angles), xy[:, None, 1] + R * np.sin(angles)], axis=-1)[hit]
    # each hit point is within a cell of an occupied cell
    rows, cols = g.world_to_cell(ends)
    near = np.zeros(len(rows), dtype=bool)
    for dr in (-1, 0, 1):
        for dc in (-1, 0, 1):
            rr, cc = rows + dr, cols + dc
            ok = g.in_bounds(rr, cc)
            near[ok] |= g.occupied[rr[ok], cc[ok]]
    assert near.mean() > 0.99
