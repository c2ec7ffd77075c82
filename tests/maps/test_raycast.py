"""Analytic ray casting: the culled numba kernel against the brute-force reference, and exact cases."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from live_bt.maps.raycast import RayCaster, cast_rays, cast_rays_reference
from live_bt.maps.vectormap import load_vectormap, read_segments

SQUARE = np.array([[0, 0, 4, 0], [4, 0, 4, 4], [4, 4, 0, 4], [0, 4, 0, 0]], dtype=float)


def _hit_t(seg: np.ndarray, x: float, y: float, a: float) -> float:
    """Range at which the beam meets one segment (inf if it misses), by the reference."""
    r, i = cast_rays_reference(seg[None, :], x, y, [a])
    return r[0] if i[0] >= 0 else math.inf


def assert_matches_reference(segments, x, y, angles, rmin, rmax):
    r, i = cast_rays(segments, x, y, angles, rmin, rmax)
    rr, ri = cast_rays_reference(segments, x, y, angles, rmin, rmax)
    assert r.dtype == np.float64 and i.dtype == np.int64
    np.testing.assert_allclose(r, rr, rtol=0, atol=1e-9)
    assert np.array_equal(i >= 0, ri >= 0)
    for j in np.nonzero(i != ri)[0]:  # only an exact tie may pick another segment, at the same range
        assert abs(_hit_t(segments[i[j]], x, y, angles[j]) - rr[j]) < 1e-9


# half-metre grid points (shared endpoints, collinear walls, grazing beams) and general floats; magnitudes
# below a micrometre are left out, where the reference's own rounding decides a hit
coord = st.one_of(st.integers(-12, 12).map(lambda v: v / 2.0),
                  st.floats(-6, 6, allow_nan=False).filter(lambda v: v == 0.0 or abs(v) > 1e-6))
segment = st.tuples(coord, coord, coord, coord)


@settings(max_examples=150, deadline=None)
@given(segs=st.lists(segment, min_size=0, max_size=25), x=coord, y=coord,
       angles=st.lists(st.floats(-10, 10, allow_nan=False), min_size=1, max_size=40),
       rmin=st.sampled_from([0.0, 0.1, 1.0]), rmax=st.sampled_from([3.0, 8.0, np.inf]))
def test_random_maps_match_brute_force(segs, x, y, angles, rmin, rmax):
    assert_matches_reference(np.array(segs, dtype=float).reshape(-1, 4), x, y, np.array(angles), rmin, rmax)


@settings(max_examples=60, deadline=None)
@given(seed=st.integers(0, 2**31), n=st.integers(1, 60), yaw=st.floats(-7, 7, allow_nan=False))
def test_random_scans_match_brute_force(seed, n, yaw):
    """Regular scans (sorted beams that wrap through +-pi) from a random pose, segments around it."""
    rng = np.random.default_rng(seed)
    segs = rng.uniform(-5, 5, (n, 4))
    segs[: n // 2] = np.round(segs[: n // 2])  # shared endpoints, axis-aligned walls, grazing beams
    x, y = (float(v) for v in np.round(rng.uniform(-3, 3, 2), 1))
    angles = yaw + np.linspace(-3 * np.pi / 4, 3 * np.pi / 4, 271)
    assert_matches_reference(segs, x, y, angles, 0.05, 6.0)


def test_square_room_exact_ranges_and_indices():
    angles = np.array([0, np.pi / 2, np.pi, -np.pi / 2, np.pi / 4])
    r, i = cast_rays(SQUARE, 1.0, 1.0, angles)
    np.testing.assert_allclose(r, [3, 3, 1, 1, 3 * math.sqrt(2)], atol=1e-12)
    assert list(i[:4]) == [1, 2, 3, 0]
    assert i[4] in (1, 2)  # the corner (4, 4) is an endpoint of both walls


def test_full_scan_in_square_room_every_beam_hits_the_right_wall():
    angles = np.linspace(-np.pi, np.pi, 1081)
    r, i = RayCaster(SQUARE).cast(2.0, 2.0, angles, 0.0, 10.0)
    assert (i >= 0).all()
    hits = np.column_stack([2 + r * np.cos(angles), 2 + r * np.sin(angles)])
    assert np.any(np.isclose(hits, 0, atol=1e-9) | np.isclose(hits, 4, atol=1e-9), axis=1).all()
    assert (r >= 2 - 1e-12).all() and (r <= 2 * math.sqrt(2) + 1e-12).all()


def test_beam_through_doorway_gap_reaches_the_far_wall():
    # a wall at x = 2 with a 0.9 m doorway between y = 1 and y = 1.9, a far wall at x = 6
    segs = np.array([[2, -3, 2, 1], [2, 1.9, 2, 5], [6, -5, 6, 5]], dtype=float)
    r, i = cast_rays(segs, 0.0, 1.45, [0.0, math.atan2(-1.45 + 0.5, 2), math.atan2(2.5 - 1.45, 2)], 0.0, 20.0)
    assert i[0] == 2 and r[0] == pytest.approx(6.0)
    assert i[1] == 0 and i[2] == 1


def test_beam_grazing_an_endpoint_hits_it():
    # the beam along +x passes exactly through (1, 0), the end of a wall that lies above it
    segs = np.array([[1, 0, 1, 1], [3, -1, 3, 1]], dtype=float)
    r, i = cast_rays(segs, 0.0, 0.0, [0.0])
    assert i[0] == 0 and r[0] == 1.0
    # just below the endpoint it misses and sees the far wall
    r, i = cast_rays(segs, 0.0, -1e-9, [0.0])
    assert i[0] == 1 and r[0] == pytest.approx(3.0)


def test_pose_exactly_on_a_segment():
    segs = np.vstack([SQUARE, [[1, 2, 3, 2]]])  # an inner wall through the pose (2, 2)
    angles = np.array([np.pi / 2, -np.pi / 2, 0.0, np.pi])
    # range_min = 0: the wall under the pose is seen at range 0, except by beams along it (parallel)
    r, i = cast_rays(segs, 2.0, 2.0, angles, 0.0, 10.0)
    assert list(i[:2]) == [4, 4] and list(r[:2]) == [0.0, 0.0]
    assert list(i[2:]) == [1, 3] and r[2:] == pytest.approx([2.0, 2.0])
    # range_min > 0: it is ignored, beams see the room's walls
    r, i = cast_rays(segs, 2.0, 2.0, angles, 0.05, 10.0)
    assert list(i) == [2, 0, 1, 3] and r == pytest.approx([2.0, 2.0, 2.0, 2.0])
    assert_matches_reference(segs, 2.0, 2.0, np.linspace(-np.pi, np.pi, 361), 0.0, 10.0)


def test_min_and_max_range():
    segs = np.array([[0.5, -1, 0.5, 1], [3, -1, 3, 1]], dtype=float)
    r, i = cast_rays(segs, 0.0, 0.0, [0.0], range_min=0.6)
    assert i[0] == 1 and r[0] == 3.0  # the near wall is inside range_min
    r, i = cast_rays(segs, 0.0, 0.0, [0.0], range_min=0.6, range_max=2.0)
    assert i[0] == -1 and r[0] == 2.0  # nothing within range: max range, no segment
    r, i = cast_rays(segs, 0.0, 0.0, [0.0], range_min=0.6, range_max=3.0)
    assert i[0] == 1 and r[0] == 3.0  # a hit exactly at range_max counts
    r, i = cast_rays(segs, 0.0, 0.0, [np.pi])
    assert i[0] == -1 and r[0] == np.inf


def test_empty_map_and_bad_input():
    r, i = cast_rays(np.zeros((0, 4)), 0, 0, [0.0, 1.0], 0.1, 5.0)
    assert list(r) == [5.0, 5.0] and list(i) == [-1, -1]
    with pytest.raises(ValueError, match="range_min"):
        cast_rays(SQUARE, 1, 1, [0.0], -1.0, 5.0)
    with pytest.raises(ValueError, match=r"\(N, 4\)"):
        RayCaster(np.zeros((3, 3)))
    with pytest.raises(ValueError, match="finite pose"):
        cast_rays(SQUARE, np.nan, 1, [0.0])
    with pytest.raises(ValueError, match="finite angles"):
        RayCaster(SQUARE).cast_scans([[1, 1, 0]], [0.0, np.inf])


@pytest.mark.parametrize("shuffle", [False, True])
def test_cast_scans_match_brute_force(shuffle):
    """cast_scans is one cast per pose at yaw + local angles, ascending or shuffled."""
    rng = np.random.default_rng(3)
    segs = rng.uniform(-5, 5, (40, 4))
    caster = RayCaster(segs)
    poses = np.column_stack([rng.uniform(-2, 2, (30, 2)), rng.uniform(-7, 7, 30)])
    local = np.linspace(-2.3, 2.3, 301)
    if shuffle:
        local = rng.permutation(local)
    R, I = caster.cast_scans(poses, local, 0.05, 8.0)
    assert R.shape == I.shape == (30, 301)
    for p in range(len(poses)):
        rr, ri = cast_rays_reference(segs, poses[p, 0], poses[p, 1], poses[p, 2] + local, 0.05, 8.0)
        np.testing.assert_allclose(R[p], rr, atol=1e-9)
        assert np.array_equal(I[p], ri)


def test_the_spatial_index_finds_every_nearest_segment():
    """A 30 m x 30 m room (long walls crossing many index cells), its west half cluttered by short segments,
    each segment twice (an exact tie: the lower row wins); moving segments given per cast; poses in the
    clutter, in the open half (beams reach far) and outside the indexed box: every range and index as the
    brute-force reference gives them, bit for bit."""
    rng = np.random.default_rng(11)
    centre = rng.uniform(0.0, 1.0, (1496, 2)) * [15.0, 30.0]
    half = rng.uniform(-0.5, 0.5, (1496, 2))
    walls = np.array([[0, 0, 30, 0], [30, 0, 30, 30], [30, 30, 0, 30], [0, 30, 0, 0]], dtype=float)
    segs = np.vstack([np.hstack([centre - half, centre + half]), walls] * 2)
    extra = np.array([[10.0, 10.0, 10.5, 10.2], [20.0, 5.0, 20.0, 6.0]])
    caster = RayCaster(segs)
    assert caster._grid[3] * caster._grid[4] > 500
    local = np.linspace(-3 * np.pi / 4, 3 * np.pi / 4, 541)
    poses = np.column_stack([rng.uniform(-3.0, 33.0, (25, 2)), rng.uniform(-np.pi, np.pi, 25)])
    poses[:3, :2] = [[10.2, 10.4], [19.5, 5.5], [-2.0, 15.0]]
    for extra_rows in (None, extra):
        R, I = caster.cast_scans(poses, local, 0.02, 12.0, extra=extra_rows)
        every = segs if extra_rows is None else np.vstack([segs, extra_rows])
        for (x, y, yaw), r_batch, i_batch in zip(poses, R, I):
            r, i = caster.cast(x, y, yaw + local, 0.02, 12.0, extra=extra_rows)
            rr, ri = cast_rays_reference(every, x, y, yaw + local, 0.02, 12.0)
            assert np.array_equal(r, rr) and np.array_equal(i, ri)
            assert np.array_equal(r_batch, rr) and np.array_equal(i_batch, ri)
            assert (ri[ri >= 0] < 1500).all() or extra_rows is not None


@pytest.mark.parametrize("name", ["AHG_Apartment", "GDC1"])
def test_real_maps_match_brute_force(shared_data, name):
    path = shared_data / "amrl_maps" / f"{name}.vectormap.txt"
    for segs in (read_segments(path), load_vectormap(path).segments):
        rng = np.random.default_rng(7)
        lo, hi = segs[:, :2].min(axis=0), segs[:, :2].max(axis=0)
        caster = RayCaster(segs)
        angles = np.linspace(-3 * np.pi / 4, 3 * np.pi / 4, 1081)
        poses = np.column_stack([rng.uniform(lo, hi, (4, 2)), rng.uniform(-np.pi, np.pi, 4)])
        batch_r, batch_i = caster.cast_scans(poses, angles, 0.02, 20.0)
        for (x, y, yaw), br, bi in zip(poses, batch_r, batch_i):
            r, i = caster.cast(x, y, yaw + angles, 0.02, 20.0)
            rr, ri = cast_rays_reference(segs, x, y, yaw + angles, 0.02, 20.0)
            np.testing.assert_allclose(r, rr, atol=1e-9)
            assert np.array_equal(i >= 0, ri >= 0)
            np.testing.assert_allclose(br, rr, atol=1e-9)
            assert np.array_equal(bi >= 0, ri >= 0)


def test_extra_segments_are_cast_against_and_indexed_after_the_static_ones():
    caster = RayCaster(SQUARE)
    person = np.array([[2.5, 0.5, 2.5, 1.5]])  # a short obstacle in front of the +x wall
    r, i = caster.cast(1.0, 1.0, [0.0, np.pi / 2], extra=person)
    assert list(i) == [4, 2] and r == pytest.approx([1.5, 3.0])
    R, I = caster.cast_scans([[1.0, 1.0, 0.0]], [0.0, np.pi / 2], extra=person)
    assert list(I[0]) == [4, 2] and R[0] == pytest.approx([1.5, 3.0])
    r, i = caster.cast(1.0, 1.0, [0.0])  # the caster itself is unchanged
    assert i[0] == 1 and r[0] == pytest.approx(3.0)
