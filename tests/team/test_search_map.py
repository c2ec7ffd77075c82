"""Search map (paper II-A): prior / static values, Bayesian free-space updates clipped by line of sight,
sensor layers, entropy of eq. 1 kept incrementally, and the OccupancyGrid export."""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from live_bt.errors import InputError
from live_bt.fov import camera_triangle, lidar_rectangle
from live_bt.geometry import Pose2D
from live_bt.maps.convert import rasterize
from live_bt.maps.occupancy import OccupancyGrid
from live_bt.maps.vectormap import load_vectormap
from live_bt.team.search_map import SearchMap, SearchMapParams, SensorModel

ROOM = np.array([[0, 0, 10, 0], [10, 0, 10, 8], [10, 8, 0, 8], [0, 8, 0, 0], [5, 2, 5, 8]], float)


def room_map(params=None):
    grid = rasterize(ROOM, 0.05, padding=0.25)
    return SearchMap(grid, params, los_segments=ROOM)


def cell_centres(sm):
    h, w = sm.shape
    cols, rows = np.meshgrid(np.arange(w), np.arange(h))
    return (sm.origin[0] + (cols + 0.5) * sm.resolution, sm.origin[1] + (rows + 0.5) * sm.resolution)


def h(p):
    return -(p * math.log(p) + (1 - p) * math.log(1 - p))


def test_prior_static_cells_and_initial_entropy():
    sm = room_map()
    assert np.all(sm.prob[sm.static] == 1.0)
    assert np.all(sm.prob[~sm.static] == 0.5)
    n_free = int((~sm.static).sum())
    assert sm.entropy() == pytest.approx(n_free * math.log(2))
    assert sm.entropy_exact() == pytest.approx(sm.entropy())


def test_lidar_fov_frees_visible_cells_only_inside_the_rectangle():
    sm = room_map()
    fov = lidar_rectangle(Pose2D(2.5, 4.0, 0.0), 1.0, 1.5)
    n = sm.update(fov)
    x, y = cell_centres(sm)
    inside = fov.contains(np.column_stack([x.ravel(), y.ravel()])).reshape(sm.shape)
    free = ~sm.static
    assert n == int(sm.lidar_seen.sum()) > 0
    assert np.all(sm.prob[inside & free] == 0.0)
    assert np.all(sm.prob[~inside & free] == 0.5)
    assert not sm.camera_seen.any()
    assert np.array_equal(sm.lidar_seen & free, inside & free)


def test_cells_behind_a_wall_are_not_seen():
    sm = room_map()
    # a lidar window straddling the interior wall x = 5 (which spans y 2..8); the sensor is left of it
    fov = lidar_rectangle(Pose2D(4.0, 5.0, 0.0), 1.5, 3.0)
    sm.update(fov)
    x, y = cell_centres(sm)
    inside = fov.contains(np.column_stack([x.ravel(), y.ravel()])).reshape(sm.shape)
    behind = inside & (x > 5.1) & (y > 3.6)          # shadowed by the wall from (4, 5)
    front = inside & (x < 4.9) & ~sm.static
    assert behind.sum() > 500 and front.sum() > 500
    assert not sm.lidar_seen[behind].any()
    assert np.all(sm.prob[behind] == 0.5)
    assert np.all(sm.prob[front] == 0.0)
    # below the wall's end (y < 2) the view passes round it
    around = inside & (x > 5.2) & (y < 1.5) & (y > 0.3)
    if around.any():
        assert sm.lidar_seen[around].mean() > 0.5


def test_camera_triangle_marks_the_camera_layer():
    sm = room_map()
    fov = camera_triangle(Pose2D(1.0, 4.0, 0.0), math.radians(58), 3.0)
    sm.update(fov)
    assert sm.camera_seen.any() and not sm.lidar_seen.any()
    assert sm.camera_seen_at(np.array([[3.0, 4.0], [3.0, 6.5], [8.0, 4.0]])).tolist() == [True, False, False]
    assert sm.lidar_seen_at(np.array([[3.0, 4.0]])).tolist() == [False]
    # outside the grid is never seen
    assert sm.camera_seen_at(np.array([[-50.0, 0.0]])).tolist() == [False]


def test_visibility_agrees_with_exact_line_of_sight_on_a_real_map(shared_data):
    vmap = load_vectormap(shared_data / "amrl_maps" / "AHG_Apartment.vectormap.txt")
    grid = rasterize(vmap, 0.05)
    rng = np.random.default_rng(3)
    free_idx = np.argwhere(grid.data == 0)
    checked = mismatched = 0
    for _ in range(6):
        r, c = free_idx[rng.integers(len(free_idx))]
        pose = Pose2D(grid.origin.x + (c + 0.5) * 0.05, grid.origin.y + (r + 0.5) * 0.05, rng.uniform(-3, 3))
        sm = SearchMap(grid, SearchMapParams(los_tolerance=0.0), los_segments=vmap)
        fov = lidar_rectangle(pose, 3.0, 3.0)
        sm.update(fov)
        x, y = cell_centres(sm)
        pts = np.column_stack([x.ravel(), y.ravel()])
        inside = fov.contains(pts)
        pts = pts[inside]
        truth = ~_blocked(np.array([pose.x, pose.y]), pts, vmap.segments)
        got = sm.lidar_seen.ravel()[inside]
        checked += len(pts)
        mismatched += int((truth != got).sum())
    assert checked > 10000
    assert mismatched / checked < 0.01


def _blocked(origin, pts, segs):
    """Exact reference: the segment origin -> point crosses a map segment."""
    out = np.zeros(len(pts), dtype=bool)
    for x1, y1, x2, y2 in segs:
        r = pts - origin
        s = np.array([x2 - x1, y2 - y1])
        qp = np.array([x1, y1]) - origin
        den = r[:, 0] * s[1] - r[:, 1] * s[0]
        with np.errstate(divide="ignore", invalid="ignore"):
            t = (qp[0] * s[1] - qp[1] * s[0]) / den
            u = (qp[0] * r[:, 1] - qp[1] * r[:, 0]) / den
        out |= (np.abs(den) > 1e-12) & (t >= 0) & (t < 1) & (u >= 0) & (u <= 1)
    return out


def test_incremental_entropy_matches_recomputation_and_never_rises():
    sm = room_map()
    rng = np.random.default_rng(7)
    last = sm.entropy()
    for i in range(40):
        pose = Pose2D(rng.uniform(0.5, 9.5), rng.uniform(0.5, 7.5), rng.uniform(-3, 3))
        fov = lidar_rectangle(pose, 1.5, 2.0) if i % 2 else camera_triangle(pose, 1.0, 3.0)
        sm.update(fov)
        assert sm.entropy() <= last + 1e-9
        last = sm.entropy()
    assert sm.entropy() == pytest.approx(sm.entropy_exact(), rel=1e-9)
    assert sm.entropy() < 0.9 * (~sm.static).sum() * math.log(2)


def test_entropy_in_bits():
    sm = room_map(SearchMapParams(entropy_base=2.0))
    assert sm.entropy() == pytest.approx(float((~sm.static).sum()))


def test_soft_sensor_model_follows_bayes_rule():
    model = SensorModel(p_detect=0.9, p_false_alarm=0.1)
    sm = room_map(SearchMapParams(lidar=model, camera=model))
    fov = lidar_rectangle(Pose2D(2.5, 4.0, 0.0), 0.5, 0.5)
    sm.update(fov)
    r, c, _ = sm.world_to_cell(np.array([[2.5, 4.0]]))
    p1 = 0.1 * 0.5 / (0.1 * 0.5 + 0.9 * 0.5)
    assert sm.prob[r[0], c[0]] == pytest.approx(p1)
    sm.update(fov)
    p2 = 0.1 * p1 / (0.1 * p1 + 0.9 * (1 - p1))
    assert sm.prob[r[0], c[0]] == pytest.approx(p2)
    n_seen = int((sm.lidar_seen & ~sm.static).sum())
    n_free = int((~sm.static).sum())
    assert sm.entropy() == pytest.approx((n_free - n_seen) * math.log(2) + n_seen * h(p2), rel=1e-9)
    assert sm.to_occupancy_data()[r[0], c[0]] == round(100 * p2)


def test_hits_are_seen_occupied_not_free():
    sm = room_map()
    fov = lidar_rectangle(Pose2D(2.5, 4.0, 0.0), 1.0, 1.5)
    hit = np.array([[3.0, 4.2]])
    sm.update(fov, hits=hit)
    r, c, _ = sm.world_to_cell(hit)
    assert sm.prob[r[0], c[0]] == 1.0
    r2, c2, _ = sm.world_to_cell(np.array([[3.0, 3.8]]))
    assert sm.prob[r2[0], c2[0]] == 0.0
    assert sm.entropy() == pytest.approx(sm.entropy_exact())


def test_occupancy_export_uses_ros_conventions():
    sm = room_map()
    sm.update(lidar_rectangle(Pose2D(2.5, 4.0, 0.0), 1.0, 1.5))
    out = sm.to_occupancy_data()
    assert out.dtype == np.int8 and out.shape == sm.shape
    assert set(np.unique(out).tolist()) == {-1, 0, 100}
    assert np.all(out[sm.static] == 100)
    assert np.all(out[sm.lidar_seen & ~sm.static] == 0)
    assert np.all(out[~sm.lidar_seen & ~sm.static] == -1)


def test_fov_outside_the_grid_is_ignored_and_bad_input_is_named():
    sm = room_map()
    assert sm.update(lidar_rectangle(Pose2D(100.0, 100.0, 0.0), 1.0, 1.0)) == 0
    assert sm.entropy() == pytest.approx(sm.entropy_exact())
    with pytest.raises(InputError, match="'resolutoin'"):
        SearchMapParams.from_dict({"resolutoin": 1}, "mission.yaml:12")
    with pytest.raises(InputError, match="lidar.p_miss"):
        SearchMapParams.from_dict({"lidar": {"p_miss": 0.1}})
    with pytest.raises(InputError, match="p_false_alarm"):
        SearchMapParams.from_dict({"camera": {"p_detect": 0.5, "p_false_alarm": 0.6}})
    params = SearchMapParams.from_dict({"camera": {"p_detect": 0.8}, "prior": 0.4})
    assert params.camera.p_detect == 0.8 and params.lidar.p_detect == 1.0 and params.prior == 0.4
    with pytest.raises(InputError):
        SearchMap(OccupancyGrid(np.zeros((4, 4), np.int8), 0.1), los_segments=None).update(
            type("F", (), {"kind": "sonar"})())


def test_incremental_entropy_stays_exact_with_a_soft_model_and_hits():
    model = SensorModel(p_detect=0.8, p_false_alarm=0.05)
    sm = room_map(SearchMapParams(lidar=model, camera=SensorModel(0.95, 0.01)))
    rng = np.random.default_rng(9)
    for i in range(30):
        pose = Pose2D(rng.uniform(0.5, 9.5), rng.uniform(0.5, 7.5), rng.uniform(-3, 3))
        fov = lidar_rectangle(pose, 1.5, 2.0) if i % 3 else camera_triangle(pose, 1.0, 3.0)
        hits = rng.uniform([0, 0], [10, 8], size=(20, 2))
        sm.update(fov, hits=hits)
    assert sm.entropy() == pytest.approx(sm.entropy_exact(), rel=1e-9)
    assert 0.0 < sm.prob[~sm.static].min() < 0.5 < sm.prob[~sm.static].max() < 1.0


def test_rotated_grid_origin_is_refused():
    with pytest.raises(InputError, match="origin"):
        SearchMap(OccupancyGrid(np.zeros((4, 4), np.int8), 0.1, Pose2D(0.0, 0.0, 0.3)))


@settings(max_examples=30, deadline=None)
@given(x=st.floats(-2.0, 12.0), y=st.floats(-2.0, 10.0), yaw=st.floats(-math.pi, math.pi),
       camera=st.booleans(), size=st.floats(0.3, 5.0))
def test_an_update_only_touches_visible_cells_inside_the_fov(x, y, yaw, camera, size):
    sm = room_map()
    before = sm.prob.copy()
    pose = Pose2D(x, y, yaw)
    fov = camera_triangle(pose, 1.0, size) if camera else lidar_rectangle(pose, size / 2, size)
    n = sm.update(fov)
    xs, ys = cell_centres(sm)
    inside = fov.contains(np.column_stack([xs.ravel(), ys.ravel()])).reshape(sm.shape)
    changed = sm.prob != before
    layer = sm.camera_seen if camera else sm.lidar_seen
    assert not (changed & ~inside).any() and not (layer & ~inside).any()
    assert np.all(sm.prob[changed] == 0.0) and not (changed & sm.static).any()
    assert n == int(layer.sum())
    assert sm.entropy() == pytest.approx(sm.entropy_exact(), rel=1e-10, abs=1e-9)


def test_returns_hide_what_lies_behind_them():
    # the lidar returns off an unmapped box at x = 3 (y 3.5..4.5) shadow the floor behind it
    sm = room_map()
    box_face = np.column_stack([np.full(41, 3.0), np.linspace(3.5, 4.5, 41)])
    fov = lidar_rectangle(Pose2D(2.0, 4.0, 0.0), 1.5, 2.8)
    sm.update(fov, hits=box_face)
    assert sm.lidar_seen_at(np.array([[2.5, 4.0], [2.98, 4.0]])).all()
    assert not sm.lidar_seen_at(np.array([[3.5, 4.0], [4.5, 4.2], [4.5, 3.8]])).any()
    r, c, _ = sm.world_to_cell(np.array([[3.0, 4.0], [4.5, 4.0]]))
    assert sm.prob[r[0], c[0]] == 1.0 and sm.prob[r[1], c[1]] == 0.5
    assert sm.lidar_seen_at(np.array([[4.5, 5.4], [4.5, 2.6]])).all()     # past the shadow (26.6 deg)
    assert sm.entropy() == pytest.approx(sm.entropy_exact())
