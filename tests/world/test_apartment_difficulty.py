"""The apartment's target difficulties are real geometry, and every room is reachable through its doorways."""

from __future__ import annotations

import math

import numpy as np
import pytest

from live_bt.geometry import densify as _densify
from live_bt.maps.navgrid import NavGrid
from live_bt.maps.vectormap import VectorMap
from live_bt.maps.visibility import (
    VisibilityParams,
    lidar_sightings,
    outline_samples,
    reachable_free,
    visible_fraction,
    world_visibility,
)
from live_bt.world.loader import load_world, shipped_world
from live_bt.world.model import TargetLocation, World, box_polygon

# a point well inside every room of the drawing (the rooms the doorways must connect)
ROOMS = {"living room": (5.0, 5.5), "kitchen": (15.0, 4.5), "corridor": (10.0, 11.0), "bedroom 1": (3.5, 14.5),
         "bathroom": (9.0, 15.5), "bedroom 2": (15.5, 16.0), "hall": (25.0, 10.0)}
ROBOT_RADIUS = 0.3          # the A1, the wider of the two robots
CAMERA_HFOV = math.radians(58.0)


@pytest.fixture(scope="module")
def world():
    return load_world(shipped_world("apartment"))


@pytest.fixture(scope="module")
def visibility(world):
    return world_visibility(world, VisibilityParams(camera_range=4.0, robot_radius=ROBOT_RADIUS))


def _fractions(visibility, difficulty):
    return [v.fraction for v in visibility.values() if v.difficulty == difficulty]


def test_easy_locations_are_seen_from_more_floor_than_medium_than_hard(visibility):
    easy, medium, hard = (_fractions(visibility, d) for d in ("easy", "medium", "hard"))
    assert easy and medium and hard
    # every easy location beats every medium one, by a margin; the same for medium over hard
    assert min(easy) > 2 * max(medium), visibility
    assert min(medium) > 2 * max(hard), visibility
    # easy = open floor (several percent of the whole reachable space), hard = a few poses (< 1 %)
    assert min(easy) > 0.05 and max(hard) < 0.01


def test_every_location_has_a_nearby_viewpoint(world, visibility):
    """A robot that deliberately drives close to the object can see it (what LIVE's priority waypoint does)."""
    for name, v in visibility.items():
        assert v.seen_cells > 0, name
        t = world.targets[name]
        xy = v.grid.cell_centers()[v.seen]
        assert np.hypot(xy[:, 0] - t.x, xy[:, 1] - t.y).min() < 2.0, name


def test_visibility_is_blocked_by_walls_and_the_target_itself():
    room = np.array([[0, 0, 10, 0], [10, 0, 10, 10], [10, 10, 0, 10], [0, 10, 0, 0], [5, 2, 5, 8.0]])
    target = box_polygon(3.0, 5.0, 0.0, 0.55, 0.35)
    occ = np.vstack([room, np.hstack([target, np.roll(target, -1, axis=0)])])
    cams = np.array([[1.0, 5.0], [4.9, 5.0], [7.0, 5.0], [3.0, 9.5], [3.0, 5.2 + 3.9]])
    f = visible_fraction(cams, target, occ, VisibilityParams(camera_range=4.0))
    assert f[0] > 0.2                     # in front of the short side, nothing between
    assert 0 < f[1] < 0.5                 # close, one side of the box hides the others
    assert f[2] == 0.0                    # behind the wall at x = 5
    assert f[3] == 0.0                    # beyond the 4 m range
    assert f[4] > 0.2                     # just inside the range
    assert len(outline_samples(target, 0.05)) == pytest.approx(2 * (0.55 + 0.35) / 0.05, abs=4)
    # with a 58 degree camera, looking away from the target sees nothing
    poses = np.array([[1.0, 5.0, 0.0], [1.0, 5.0, math.pi]])
    g = visible_fraction(poses, target, occ, VisibilityParams(), hfov=CAMERA_HFOV)
    assert g[0] == pytest.approx(f[0]) and g[1] == 0.0


def test_every_room_is_reachable_from_every_start_pose(world):
    nav = NavGrid(world.static_grid(0.05), ROBOT_RADIUS)
    for i, ic in enumerate(world.initial_conditions):
        for role, pose in ic.items():
            assert nav.is_free((pose.x, pose.y)), (i, role)
            for room, xy in ROOMS.items():
                assert nav.is_free(xy), room
                assert nav.reachable((pose.x, pose.y), xy), (i, role, room)


def test_doorways_are_at_least_0_9_m_wide(world):
    """Through every doorway a 0.9 m wide disc-robot passes: the rooms stay connected at 0.45 m inflation."""
    nav = NavGrid(world.static_grid(0.05), 0.45)
    start = ROOMS["hall"]
    for room, xy in ROOMS.items():
        assert nav.reachable(start, xy), room


def test_a_tour_through_the_middle_of_rooms_sees_easy_targets_and_misses_hard_ones(world):
    """The experiment's premise: a lidar-coverage-like path through room centres, camera looking ahead."""
    nav = NavGrid(world.static_grid(0.05), 0.35)
    stops = {"hall north": (25.0, 16.0), "hall south": (25.0, 4.0), **ROOMS}
    order = ["hall north", "hall south", "kitchen", "living room", "corridor", "bedroom 1", "bathroom", "bedroom 2"]
    legs = [nav.plan(stops[a], stops[b]) for a, b in zip(order, order[1:])]
    assert all(leg is not None for leg in legs)
    pts = _densify(np.vstack(legs), 0.1)
    heading = np.arctan2(*np.diff(pts, axis=0).T[::-1])
    seen = {}
    for name in world.targets:
        occ = world.all_segments([name])
        poly = world.target_polygon(name)
        both_ways = [np.column_stack([pts[1:], heading]), np.column_stack([pts[:-1], heading + math.pi])]
        seen[name] = [bool((visible_fraction(p, poly, occ, VisibilityParams(), hfov=CAMERA_HFOV) >= 0.1).any())
                      for p in both_ways]
    by = {d: [s for n, s in seen.items() if world.targets[n].difficulty == d] for d in ("easy", "medium", "hard")}
    assert all(all(s) for s in by["easy"]), seen
    assert not any(any(s) for s in by["hard"]), seen
    medium = [x for s in by["medium"] for x in s]
    assert 0 < sum(medium) < len(medium), seen     # medium: sometimes seen, often missed



def _exact_fraction(cam: np.ndarray, samples: np.ndarray, occ: np.ndarray, max_range: float) -> float:
    """Reference: share of samples whose straight segment to the camera crosses no occluder."""
    seen = 0
    for s in samples:
        if np.hypot(*(s - cam)) > max_range:
            continue
        p, r = cam, s - cam
        q, e = occ[:, :2], occ[:, 2:] - occ[:, :2]
        den = r[0] * e[:, 1] - r[1] * e[:, 0]
        with np.errstate(divide="ignore", invalid="ignore"):
            t = ((q[:, 0] - p[0]) * e[:, 1] - (q[:, 1] - p[1]) * e[:, 0]) / den
            u = ((q[:, 0] - p[0]) * r[1] - (q[:, 1] - p[1]) * r[0]) / den
        seen += not ((np.abs(den) > 1e-12) & (t > 0) & (t < 1) & (u >= 0) & (u <= 1)).any()
    return seen / len(samples)


def test_visible_fraction_agrees_with_exact_line_of_sight(world):
    rng = np.random.default_rng(7)
    params = VisibilityParams()
    for name in ("Behind Fridge", "Kitchen Island", "Living Room Rug"):
        t = world.targets[name]
        occ, poly = world.all_segments([name]), world.target_polygon(name)
        cams = np.column_stack([t.x + rng.uniform(-4, 4, 100), t.y + rng.uniform(-4, 4, 100)])
        fast = visible_fraction(cams, poly, occ, params)
        samples = outline_samples(poly, params.sample_spacing)
        exact = np.array([_exact_fraction(c, samples, occ, params.camera_range) for c in cams])
        assert np.mean(np.abs(fast - exact) <= 0.05) >= 0.97, name
        assert np.mean((fast >= params.min_visible) == (exact >= params.min_visible)) >= 0.98, name
        assert (exact > 0).any() and (exact == 0).any(), name  # the sample of cameras has both cases


def test_reachable_free_stops_at_a_doorway_narrower_than_the_robot():
    from live_bt.maps.convert import rasterize
    from live_bt.maps.visibility import reachable_free

    def two_rooms(door: float) -> np.ndarray:
        lo, hi = 4.0 - door / 2, 4.0 + door / 2
        return np.array([[0, 0, 12, 0], [12, 0, 12, 8], [12, 8, 0, 8], [0, 8, 0, 0], [6, 0, 6, lo], [6, hi, 6, 8]])

    for door, connected in ((0.5, False), (1.0, True)):
        grid = rasterize(two_rooms(door), 0.05)
        reach = reachable_free(grid, 0.3, np.array([[2.0, 4.0]]))
        (r,), (c,) = grid.world_to_cell(np.array([[10.0, 4.0]]))
        assert bool(reach[r, c]) == connected, door



def test_hard_targets_are_hidden_from_the_camera_but_not_from_the_lidar(world, visibility):
    """LIVE's premise on the map: a hard suitcase is seen by a 4 m camera from a few poses only, but the
    lidar (6 m for inspection regions) sees part of it from more reachable floor, some beyond the camera's
    range, and those returns are far enough from mapped lines to survive LIVE's drift filter."""
    for name, v in visibility.items():
        if v.difficulty != "hard":
            continue
        t = world.targets[name]
        outline = outline_samples(world.target_polygon(name), 0.05)
        assert min(_point_segments(p, world.map.segments).min() for p in outline) >= 0.4, name  # not wedged
        grid = v.grid
        reach = reachable_free(grid, ROBOT_RADIUS)
        xy = grid.cell_centers()
        lattice = np.zeros_like(reach)
        lattice[::5, ::5] = True                   # 0.25 m lattice of reachable floor within 6 m
        pts = xy[reach & lattice & (np.hypot(xy[..., 0] - t.x, xy[..., 1] - t.y) <= 6.0)]
        seen = lidar_sightings(world, name, pts) >= 2
        far = np.hypot(pts[:, 0] - t.x, pts[:, 1] - t.y) > 4.0
        assert (seen & far).sum() >= 5, name
        lidar_area = seen.sum() * (5 * grid.resolution) ** 2
        camera_area = v.seen_cells * grid.resolution ** 2
        assert lidar_area > 1.5 * camera_area, (name, lidar_area, camera_area)


def test_lidar_sightings_drop_returns_next_to_walls():
    room = np.array([[0, 0, 10, 0], [10, 0, 10, 10], [10, 10, 0, 10], [0, 10, 0, 0]], dtype=float)

    def sightings(x, y, cam, clearance=0.35):
        w = World(name="t", map=VectorMap(room, "room"), map_path=None, target_size=(0.55, 0.35),
                  targets={"s": TargetLocation("s", x, y, 0.0, "hard")})
        return int(lidar_sightings(w, "s", np.array([cam]), clearance=clearance)[0])

    in_open = sightings(5.0, 3.0, (5.0, 5.0))
    assert in_open > 10
    assert sightings(5.0, 3.0, (5.0, 5.0), clearance=0.6) == in_open   # nothing mapped near it
    # 2.5 cm off the wall: the returns at the ends of its face are next to wall returns and dropped
    assert 0 < sightings(5.0, 0.2, (5.0, 5.0)) < in_open
    assert sightings(5.0, 0.2, (5.0, 5.0), clearance=0.6) == 0
    assert sightings(0.3, 0.2, (5.0, 5.0)) == 0      # in a corner: nothing survives
    assert sightings(5.0, 3.0, (5.0, 9.5)) == 0      # beyond the 6 m range


def _point_segments(p, seg):
    """Distances from point ``p`` to each segment (N, 4)."""
    a, b = seg[:, :2], seg[:, 2:]
    ab = b - a
    t = np.clip(np.einsum("ij,ij->i", p - a, ab) / np.maximum(np.einsum("ij,ij->i", ab, ab), 1e-12), 0, 1)
    return np.hypot(*(a + t[:, None] * ab - p).T)


def test_lidar_cpp_plan_passes_hard_targets_that_only_its_lidar_sees(world):
    """The experiment's premise on a real plan (IC1): the Lidar CPP paths do not look into the hiding places,
    a camera facing the direction of travel never sees a hard target, but the lidar gets returns on each
    that LIVE can make an inspection region of."""
    from live_bt.coverage import RobotSpec, plan_coverage
    from live_bt.robot import CameraModel

    ic = world.initial_conditions[0]
    team = [RobotSpec("a1", ic["a1"], 0.5, 0.3, camera=CameraModel(hfov=math.radians(69.0))),
            RobotSpec("hsr", ic["hsr"], 0.3, 0.25, camera=CameraModel(hfov=CAMERA_HFOV))]
    plan = plan_coverage(world.static_grid(0.05), team, "lidar_cpp", seed=0)
    assert plan.coverage >= 0.99
    params = VisibilityParams()
    for name, t in world.targets.items():
        if t.difficulty != "hard":
            continue
        occ, poly = world.all_segments([name]), world.target_polygon(name)
        camera_frames = lidar_poses = 0
        for robot in team:
            pts = _densify(plan.plans[robot.name].path, 0.1)
            heading = np.arctan2(*np.diff(pts, axis=0).T[::-1])
            f = visible_fraction(np.column_stack([pts[1:], heading]), poly, occ, params, hfov=robot.camera.hfov)
            camera_frames += int((f >= params.min_visible).sum())
            lidar_poses += int((lidar_sightings(world, name, pts[::5]) >= 2).sum())
        assert camera_frames == 0, name
        assert lidar_poses >= 3, name
