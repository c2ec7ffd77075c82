"""Inspection regions (paper II-B.3) end to end on simulated scans: a box becomes a region that a camera
view retires, drift-induced wall STFs are filtered, a clean run on AHG_Apartment makes no region; plus
region life cycle, the team merge, and path-distance region selection with priority waypoints."""

import math

import numpy as np
import pytest

from live_bt.errors import InputError
from live_bt.fov import camera_triangle
from live_bt.geometry import Pose2D
from live_bt.maps.convert import rasterize
from live_bt.maps.navgrid import NavGrid
from live_bt.maps.vectormap import load_vectormap
from live_bt.perception.feature_classifier import LTF, STF, Classification, ClassifierParams, FeatureClassifier
from live_bt.perception.region_tracker import InspectionRegion, RegionParams, RegionState, RegionTracker, pool_points
from live_bt.robot import CameraModel
from live_bt.team.search_map import SearchMap
from live_bt.team.viewpoints import _dijkstra_field, nearest_region, priority_waypoint
from live_bt.testing.scans import ROOM, box, simulate_scan

BOX_XY = (6.5, 4.0)


def drive(world, static, poses, rng, regions, search_map=None, errors=None, t0=0.0, params=None, dt=1.0):
    """Classify a scan from each pose (estimate = pose + error), ``dt`` apart, and update the regions."""
    clf = drive.classifier = getattr(drive, "classifier", None) or FeatureClassifier(static, params)
    out = []
    for k, pose in enumerate(poses):
        est = pose if errors is None else errors[k]
        scan, idx = simulate_scan(world, pose, rng, stamp=t0 + dt * k)
        c = clf.classify(scan, est)
        regions.update(c, None if search_map is None else search_map.camera_seen_at, t0 + dt * k)
        out.append((c, idx))
    return out


@pytest.fixture(autouse=True)
def fresh_classifier():
    drive.classifier = None
    yield
    drive.classifier = None


POSES = [Pose2D(2, 2, 0.3), Pose2D(3, 3, 0.1), Pose2D(2.5, 5, -0.4), Pose2D(8, 1.5, 1.8), Pose2D(8.5, 6.5, -2.0)]


def test_a_region_appears_at_the_box_and_goes_away_once_a_camera_sees_it():
    rng = np.random.default_rng(11)
    world = np.vstack([ROOM, box(*BOX_XY, yaw=0.3)])
    sm = SearchMap(rasterize(ROOM, 0.05), los_segments=ROOM)
    regions = RegionTracker(id_prefix="robot_1:")
    drive(world, ROOM, POSES[:1], rng, regions, sm)
    assert regions.offered() == []                   # one scan: the box is DF
    drive(world, ROOM, POSES[1:], rng, regions, sm, t0=1.0)
    offered = regions.offered()
    assert len(offered) >= 1
    for r in offered:
        assert math.hypot(r.x - BOX_XY[0], r.y - BOX_XY[1]) < 0.6
        assert r.id.startswith("robot_1:") and r.state == "open" and r.support >= 3
        assert r.first_seen >= 1.0 and r.last_seen <= 4.0
    # a camera looks at the box from 2 m: its cells become camera-seen and the region is inspected
    sm.update(camera_triangle(Pose2D(4.5, 4.0, 0.0), math.radians(58), 4.0))
    drive(world, ROOM, POSES[1:3], rng, regions, sm, t0=5.0)
    assert regions.offered() == []
    assert {r.state for r in regions.regions} == {RegionState.INSPECTED}
    # and the box's STFs, now in camera-seen cells, make no new region
    n = len(regions.regions)
    drive(world, ROOM, POSES[3:], rng, regions, sm, t0=8.0)
    assert len(regions.regions) == n and regions.offered() == []


def test_pose_error_wall_points_are_removed_by_the_ltf_distance_filter():
    world = np.vstack([ROOM, box(*BOX_XY, yaw=0.3)])
    for seed in range(3):
        rng = np.random.default_rng(seed)
        truth, est = [], []
        for _ in range(12):
            p = Pose2D(rng.uniform(1.5, 8.5), rng.uniform(1.0, 3.5), rng.uniform(-3, 3))
            e, th = rng.uniform(0.1, 0.2), rng.uniform(0, 2 * math.pi)
            truth.append(p)
            est.append(Pose2D(p.x + e * math.cos(th), p.y + e * math.sin(th), p.yaw + rng.uniform(-1, 1) * 0.017))
        # without alignment the filter must reach past the drift: the paper's filter at 0.25 m (the default,
        # 0.1 m, is sized for aligned scans; see RegionParams)
        filtered = RegionTracker(RegionParams(ltf_distance=0.25))
        unfiltered = RegionTracker(RegionParams(ltf_distance=0.0))
        wall_non_ltf = wall_stf = 0
        drive.classifier = None
        # the classifier takes the estimate as it is (no alignment), as the paper's filter assumes
        for c, idx in drive(world, ROOM, truth, np.random.default_rng(seed), filtered, errors=est,
                            params=ClassifierParams(refine_pose=False)):
            t = idx[c.beams]
            wall = t < len(ROOM)
            wall_non_ltf += int((c.labels[wall] != LTF).sum())
            wall_stf += int((c.labels[wall] == STF).sum())
            unfiltered.update(c, None, c.stamp)
        assert wall_non_ltf > 100 and wall_stf > 20          # the error really did knock walls off the map
        near_box = [r for r in unfiltered.offered() if math.hypot(r.x - BOX_XY[0], r.y - BOX_XY[1]) < 0.6]
        assert len(unfiltered.offered()) > len(near_box)      # without the filter walls become regions
        assert len(filtered.offered()) >= 1
        for r in filtered.offered():                          # with it, only the box does
            assert math.hypot(r.x - BOX_XY[0], r.y - BOX_XY[1]) < 0.6, (seed, r)


def test_a_suitcase_against_a_wall_survives_the_ltf_distance_filter():
    # back 5 cm from the wall x = 0, front face 0.4 m out: the drift filter must not eat it
    world = np.vstack([ROOM, box(0.225, 4.5, 0.55, 0.35, yaw=math.pi / 2)])
    regions = RegionTracker()
    poses = [Pose2D(2.5, 3, 2.5), Pose2D(3, 5, 3.0), Pose2D(2, 6, -2.5), Pose2D(2.2, 4.4, 3.1)]
    drive(world, ROOM, poses, np.random.default_rng(0), regions)
    (r,) = regions.offered()
    assert abs(r.y - 4.5) < 0.2 and 0.2 < r.x < 0.6


def test_a_suitcase_in_a_slot_beside_mapped_furniture_becomes_a_region():
    # results.md cause 1: a mapped block ("fridge", x 8.66-9.46) leaves a 0.54 m slot to the wall x = 10; a
    # 0.35 m-wide suitcase stands in it, its face 0.125 m inside. Its edge points are LTFs of the walls beside
    # it (eq. 2), so a filter much wider than the aligned scans' residual drift removes all of it (the old
    # default, 0.35 m); the paper's filter at the default distance keeps its middle.
    fridge = box(9.06, 0.4, 0.8, 0.8)
    static = np.vstack([ROOM, fridge])
    world = np.vstack([static, box(9.73, 0.4, 0.55, 0.35, yaw=math.pi / 2)])
    poses = [Pose2D(9.7, 3.0, -1.57), Pose2D(9.3, 2.6, -1.4), Pose2D(9.8, 2.2, -1.6), Pose2D(9.5, 3.4, -1.5),
             Pose2D(9.0, 2.8, -1.2)]
    regions, wide = RegionTracker(), RegionTracker(RegionParams(ltf_distance=0.35))
    drive.classifier = FeatureClassifier(static)
    for (c, _idx), t in zip(drive(world, static, poses, np.random.default_rng(0), regions), range(len(poses))):
        wide.update(c, None, float(t))
    (r,) = regions.offered()
    assert abs(r.x - 9.73) < 0.15 and 0.5 < r.y < 0.8
    assert wide.offered() == []


def _ahg_edges(nav_path, vmap, spacing=0.75, clearance=0.35):
    """Poses along each edge of the AHG navigation graph, heading along the edge, kept clear of walls."""
    rows = [[float(v) for v in line.split(",")] for line in nav_path.read_text().splitlines() if line.strip()]
    nodes = {int(r[0]): (r[1], r[2]) for r in rows if r[3] > 0}
    edges = {tuple(sorted((int(r[0]), int(n)))) for r in rows for n in r[4:] if int(n) in nodes}
    out = []
    for a, b in sorted(edges):
        (x0, y0), (x1, y1) = nodes[a], nodes[b]
        n = max(2, int(math.hypot(x1 - x0, y1 - y0) / spacing))
        yaw = math.atan2(y1 - y0, x1 - x0)
        poses = [Pose2D(x0 + (x1 - x0) * f, y0 + (y1 - y0) * f, yaw) for f in np.linspace(0, 1, n)]
        clear = _distance_to_segments(np.array([[p.x, p.y] for p in poses]), vmap.segments)
        out.append([p for p, d in zip(poses, clear) if d > clearance])
    return out


def _distance_to_segments(pts, segs):
    a, b = segs[None, :, :2], segs[None, :, 2:]
    ab = b - a
    t = np.clip(np.einsum("ijk,ijk->ij", pts[:, None] - a, ab) / np.maximum((ab ** 2).sum(-1), 1e-12), 0, 1)
    return np.hypot(*(pts[:, None] - (a + t[..., None] * ab)).transpose(2, 0, 1)).min(axis=1)


def test_clean_run_on_ahg_apartment_walls_are_ltf_and_no_region_without_an_object(shared_data):
    vmap = load_vectormap(shared_data / "amrl_maps" / "AHG_Apartment.vectormap.txt")
    edges = _ahg_edges(shared_data / "amrl_maps" / "AHG_Apartment.navigation.txt", vmap)
    route = [p for edge in edges for p in edge][::2]
    assert len(route) > 40
    rng = np.random.default_rng(21)
    regions = RegionTracker()
    points = ltf = 0
    for c, _idx in drive(vmap.segments, vmap.segments, route, rng, regions):
        points += len(c.labels)        # every return is a wall: nothing unmapped in this world
        ltf += int((c.labels == LTF).sum())
    assert ltf / points > 0.95
    assert regions.regions == []
    # a suitcase on a roomy stretch of a route: the scans approaching it make a region there only
    approach, spot = _roomy_stretch(edges, vmap)
    world = np.vstack([vmap.segments, box(*spot, yaw=0.5)])
    regions = RegionTracker()
    drive.classifier = None
    drive(world, vmap.segments, approach, rng, regions)
    offered = regions.offered()
    assert len(offered) >= 1
    assert all(math.hypot(r.x - spot[0], r.y - spot[1]) < 0.6 for r in offered)


def _roomy_stretch(edges, vmap):
    """Poses 1.5-4 m before a route point that is 1 m clear of every wall, and that point."""
    for edge in sorted(edges, key=len, reverse=True):
        xy = np.array([[p.x, p.y] for p in edge])
        clear = _distance_to_segments(xy, vmap.segments)
        for i in np.flatnonzero(clear > 1.0):
            d = np.hypot(*(xy[:i] - xy[i]).T)
            before = [edge[j] for j in np.flatnonzero((d > 1.5) & (d < 4.0))]
            if len(before) >= 3:
                return before, (float(xy[i, 0]), float(xy[i, 1]))
    raise AssertionError("no roomy stretch on the AHG route")


def _classification(stf=(), ltf=(), expected=None, pose=None):
    """A hand-made classification; the sensor defaults to 1 m left of the first point."""
    pts = np.array(list(stf) + list(ltf), float).reshape(-1, 2)
    labels = np.array([STF] * len(stf) + [LTF] * len(ltf), np.uint8)
    if pose is None:
        pose = Pose2D(pts[0, 0] - 1.0, pts[0, 1], 0.0) if len(pts) else Pose2D(0.0, 0.0, 0.0)
    return Classification(pts, labels, np.arange(len(pts)), pose, 0.0, expected)


def test_pooling_merges_points_within_the_radius():
    pts = np.array([[0.01, 0.01], [0.05, 0.02], [0.15, 0.1], [1.0, 1.0]])
    pooled, counts = pool_points(pts, 0.2)
    assert sorted(counts.tolist()) == [1, 3]
    assert pooled[np.argmax(counts)] == pytest.approx(pts[:3].mean(axis=0))
    assert pool_points(np.zeros((0, 2)), 0.2)[0].shape == (0, 2)


def test_support_expiry_revival_claims_and_filters():
    regions = RegionTracker(RegionParams(min_support=3, expiry_time=5.0, ltf_distance=0.3))
    regions.update(_classification(stf=[[2.0, 2.0], [2.05, 2.02]]), None, 0.0)
    assert regions.offered() == [] and len(regions.regions) == 1      # 2 < min_support
    regions.update(_classification(stf=[[2.02, 2.01]]), None, 1.0)
    (r,) = regions.offered()
    assert r.support == 3 and r.first_seen == 0.0 and r.last_seen == 1.0
    # STFs next to an LTF point of this scan, or of a scan just before, are not evidence
    regions.update(_classification(stf=[[5.0, 5.0]], ltf=[[5.1, 5.0]]), None, 1.5)
    regions.update(_classification(ltf=[[7.2, 7.0]]), None, 1.5)
    regions.update(_classification(stf=[[7.0, 7.0]]), None, 1.5)
    assert len(regions.regions) == 1
    # nor are STFs a camera has already seen
    regions.update(_classification(stf=[[9.0, 9.0]] * 5), lambda xy: xy[:, 0] > 8.5, 1.6)
    assert len(regions.regions) == 1
    # nor the body of a teammate standing there
    regions.update(_classification(stf=[[9.0, 9.0]] * 5), None, 1.65, teammates=np.array([[9.2, 9.1]]))
    assert len(regions.regions) == 1
    # nor, yet, are STFs beyond max_range of the sensor
    regions.update(_classification(stf=[[9.0, 9.0]] * 5, pose=Pose2D(0.0, 9.0, 0.0)), None, 1.7)
    assert len(regions.regions) == 1
    regions.update(_classification(), None, 6.5)
    assert r.state == "expired" and regions.offered() == []
    regions.update(_classification(stf=[[2.0, 2.0]]), None, 7.0)
    assert r.state == "open" and r.support == 4                     # the same place again revives it
    regions.claim(r.id, "robot_a")
    assert regions.open_regions() == [] and regions.offered() == [r]
    with pytest.raises(ValueError, match="claimed"):
        regions.claim(r.id, "robot_b")
    regions.update(_classification(), None, 100.0)
    assert r.state == "claimed"                                      # claims do not expire
    assert regions.release_all("robot_a") == [r] and r.state == "open" and r.claimed_by is None
    regions.mark_inspected(r.id)
    assert r.state == "inspected" and regions.offered() == []


def test_the_drift_filter_measures_to_recent_ltf_points_not_to_map_lines():
    regions = RegionTracker(RegionParams(ltf_distance=0.3, ltf_scans=2, min_support=1))
    regions.update(_classification(ltf=[[1.0, 1.0]]), None, 0.0)
    regions.update(_classification(stf=[[1.2, 1.0]]), None, 0.1)      # next to the last scan's LTF
    assert regions.regions == []
    regions.update(_classification(), None, 0.2)
    regions.update(_classification(stf=[[1.2, 1.0]]), None, 0.3)      # that LTF is 3 scans old now
    assert len(regions.offered()) == 1
    # where the map expects a return is no LTF, unless use_expected (distance to map lines) is asked for
    stf, expected = [[5.0, 5.0]], np.array([[5.08, 5.0]])
    plain, lines = RegionTracker(RegionParams(min_support=1)), RegionTracker(
        RegionParams(min_support=1, use_expected=True))
    plain.update(_classification(stf=stf, expected=expected), None, 0.0)
    lines.update(_classification(stf=stf, expected=expected), None, 0.0)
    assert len(plain.offered()) == 1 and lines.offered() == []
    with pytest.raises(InputError, match="ltf_scans"):
        RegionParams.from_dict({"ltf_scans": 0}, "mission.yaml:12")


def test_merge_fuses_trackers_without_double_counting():
    a, b = RegionTracker(id_prefix="a:"), RegionTracker(id_prefix="b:")
    a.update(_classification(stf=[[3.0, 3.0]] * 4), None, 1.0)
    b.update(_classification(stf=[[3.2, 3.1]] * 2, ltf=[[9.0, 9.0]]), None, 2.0)
    b.update(_classification(stf=[[8.0, 1.0]] * 3), None, 2.5)
    team = RegionTracker(id_prefix="team:")
    mapping = team.merge(a.regions + b.regions)
    assert len(team.regions) == 2
    assert mapping["a:0"] == mapping["b:0"] != mapping["b:1"]
    fused = team.get("a:0")
    assert fused.support == 6 and fused.first_seen == 1.0 and fused.last_seen == 2.0
    assert fused.sources == {"a:0", "b:0"} and fused.id.startswith("team:")
    assert fused.x == pytest.approx((4 * 3.0 + 2 * 3.2) / 6)
    team.merge(a.regions + b.regions)                                # re-reporting adds nothing
    assert team.get("a:0").support == 6
    a.update(_classification(stf=[[3.0, 3.0]]), None, 3.0)
    a.mark_inspected("a:0")
    team.merge(a.regions)
    assert fused.support == 7 and fused.state == "inspected"         # the more final state wins
    assert [r.id for r in team.offered()] == [mapping["b:1"]]


# ----------------------------------------------------------------------------- selection
# two rooms side by side joined by a door at the bottom of the dividing wall x = 5
TWO_ROOMS = np.array([[0, 0, 10, 0], [10, 0, 10, 6], [10, 6, 0, 6], [0, 6, 0, 0], [5, 6, 5, 1.2]], float)


def _navgrid(segs=TWO_ROOMS):
    return NavGrid(rasterize(segs, 0.05), inflation=0.25)


def _region(x, y, rid="r0"):
    return InspectionRegion(rid, x, y, 5, 0.0, 0.0)


def test_nearest_region_is_nearest_by_path_not_straight_line():
    ng = _navgrid()
    cam = CameraModel(hfov=math.radians(58), max_range=3.0)
    robot = (4.0, 5.0)
    behind_wall = _region(6.0, 5.0, "wall")     # 2 m away through the wall, far round by the door
    same_room = _region(1.0, 1.5, "room")       # 4.4 m away, same room
    choice = nearest_region([behind_wall, same_room], robot, ng, cam, TWO_ROOMS)
    assert choice.region is same_room
    field = ng.distance_field(robot)
    # the other region's best viewpoint really is farther by path
    far = priority_waypoint(behind_wall, ng, cam, TWO_ROOMS, robot_xy=robot)
    r, c = ng.world_to_cell(np.array([[far.x, far.y]]))
    assert field[r[0], c[0]] > choice.path_distance
    # a region that is claimed or has no viewpoint is not offered
    same_room.state = RegionState.CLAIMED
    assert nearest_region([behind_wall, same_room], robot, ng, cam, TWO_ROOMS).region is behind_wall


def test_priority_waypoint_is_free_in_range_facing_and_in_sight():
    ng = _navgrid()
    cam = CameraModel(hfov=math.radians(58), max_range=3.0)
    region = _region(6.0, 5.0)
    for robot in ((4.0, 5.0), (8.0, 1.0), None):
        wp = priority_waypoint(region, ng, cam, TWO_ROOMS, robot_xy=robot)
        assert wp is not None and region.no_viewpoint is False
        d = math.hypot(region.x - wp.x, region.y - wp.y)
        assert 0.8 - 1e-9 <= d <= 3.0
        assert ng.is_free(np.array([wp.x, wp.y]))
        assert abs(math.remainder(math.atan2(region.y - wp.y, region.x - wp.x) - wp.yaw, 2 * math.pi)) < 1e-9
        assert wp.x > 5.0                        # the dividing wall would block any view from the left room
        if robot is not None:
            assert np.isfinite(ng.distance_field(robot)[tuple(np.ravel(ng.world_to_cell([[wp.x, wp.y]])))])


def test_region_without_a_viewpoint_says_so():
    # a region inside a closed 1 m cupboard: no free pose can see into it
    cupboard = np.vstack([TWO_ROOMS, np.array([[7, 2, 8, 2], [8, 2, 8, 3], [8, 3, 7, 3], [7, 3, 7, 2]], float)])
    ng = _navgrid(cupboard)
    cam = CameraModel(hfov=math.radians(58), max_range=3.0)
    region = _region(7.5, 2.5)
    assert priority_waypoint(region, ng, cam, cupboard, robot_xy=(2.0, 2.0)) is None
    assert region.no_viewpoint is True
    assert nearest_region([region], (2.0, 2.0), ng, cam, cupboard) is None
    regions = RegionTracker()
    regions.update(_classification(stf=[[7.5, 2.5]] * 3), None, 0.0)
    (tracked,) = regions.offered()
    assert regions.nearest_region((2.0, 2.0), ng, cam, cupboard) is None
    assert tracked.no_viewpoint and regions.open_regions() == []


def test_fallback_dijkstra_matches_the_navgrid_distance_field():
    ng = _navgrid()
    mine = _dijkstra_field(ng, np.array([2.0, 3.0]))
    theirs = ng.distance_field((2.0, 3.0))
    assert np.array_equal(np.isfinite(mine), np.isfinite(theirs))
    ok = np.isfinite(mine)
    assert np.abs(mine[ok] - theirs[ok]).max() < 0.2
    # the far side of the dividing wall is reached only through the door
    r, c = ng.world_to_cell(np.array([[6.0, 5.0]]))
    assert mine[r[0], c[0]] > 8.0


def test_viewpoint_parameters_are_checked():
    from live_bt.team.viewpoints import ViewpointParams

    assert ViewpointParams.from_dict({"standoff": 2.0}).standoff == 2.0
    with pytest.raises(InputError, match="'stand_off'"):
        ViewpointParams.from_dict({"stand_off": 2.0}, "mission.yaml:30")
    with pytest.raises(InputError, match="min_standoff"):
        ViewpointParams(min_standoff=-1.0)
    ng = _navgrid()
    with pytest.raises(InputError, match="standof"):
        priority_waypoint(_region(6.0, 5.0), ng, CameraModel(), TWO_ROOMS, standof=1.0)
    wp = priority_waypoint(_region(6.0, 5.0), ng, CameraModel(max_range=4.0), TWO_ROOMS, standoff=3.0,
                           standoff_weight=100.0)
    assert math.hypot(wp.x - 6.0, wp.y - 5.0) == pytest.approx(3.0, abs=0.1)


def test_an_unreachable_viewpoint_is_not_a_missing_one():
    closed = np.vstack([TWO_ROOMS, np.array([[5.0, 0.0, 5.0, 1.2]])])   # the door is shut
    ng = _navgrid(closed)
    cam = CameraModel(max_range=3.0)
    region = _region(7.0, 3.0)
    assert priority_waypoint(region, ng, cam, closed, robot_xy=(2.0, 3.0)) is None
    assert region.no_viewpoint is False                          # a robot in that room could see it
    assert nearest_region([region], (2.0, 3.0), ng, cam, closed) is None
    assert priority_waypoint(region, ng, cam, closed, robot_xy=(8.0, 3.0)) is not None


# ----------------------------------------------------------------------------- in the robot runtime
class _ScanningRobot:
    """A still robot whose lidar sees ``world`` (segments) from ``true_pose``; its estimate is ``estimate``."""

    def __init__(self, world, true_pose, estimate):
        from live_bt.robot import RobotModel

        self.model, self.world, self.true_pose, self.estimate = RobotModel(), world, true_pose, estimate
        self.rng, self.t = np.random.default_rng(5), 0.0

    def pose(self):
        from live_bt.robot import PoseEstimate

        self.t += 1.0
        return PoseEstimate(self.estimate, self.t)

    def scan(self):
        return simulate_scan(self.world, self.true_pose, self.rng, stamp=self.t)[0]

    def detections(self):
        return []


class _Server:
    def __init__(self):
        self.fovs = []

    def camera_seen(self, xy):
        return np.zeros(len(xy), dtype=bool)

    def observe(self, robot, estimate, fovs, regions, detections):
        self.fovs.append(fovs)

    def teammate_poses(self, robot):
        return {}


def _runtime(robot, team_poses=None, name="a"):
    from types import SimpleNamespace

    from live_bt.executive.runtime import RobotRuntime

    log = SimpleNamespace(scan=lambda *a: None, pose=lambda *a: None, detection=lambda *a: None, fovs=lambda *a: None)
    ctx = SimpleNamespace(waypoints=SimpleNamespace(ready_for_priority=lambda now: False), failed=False)
    server = _Server()
    rt = RobotRuntime(name, robot, ctx, None, server, log, FeatureClassifier(ROOM), RegionTracker(),
                      team_poses=team_poses)
    return rt, server


def test_runtime_drops_teammates_bodies_and_places_fovs_with_the_aligned_pose():
    mate = Pose2D(5.0, 4.0, 0.0)
    world = np.vstack([ROOM, box(mate.x, mate.y, 0.5, 0.5)])      # the teammate's body, unmapped and still
    truth = Pose2D(2.0, 4.0, 0.0)
    estimate = Pose2D(2.12, 3.9, 0.01)                              # 16 cm off
    alone, _ = _runtime(_ScanningRobot(world, truth, estimate))
    poses = {"b": mate}
    team, server = _runtime(_ScanningRobot(world, truth, estimate), poses)
    for _ in range(4):
        alone.localize(0.0)
        team.localize(0.0)
    assert [math.hypot(r.x - mate.x, r.y - mate.y) < 0.6 for r in alone.regions.offered()] == [True]
    assert team.regions.offered() == [] and poses["a"] == estimate    # the runtime shares its own pose too
    for lidar, camera in server.fovs:                                 # the FoVs start at the aligned pose
        assert math.hypot(lidar.origin[0] - truth.x, lidar.origin[1] - truth.y) < 0.03
        assert camera.origin == lidar.origin


def _slot_world(crack: float = 0.0):
    """A 6 m x 6 m room with a 0.8 m wide, 3 m deep dead-end slot in its north wall; ``crack`` opens the slot's
    back wall by that much at its west corner (a scanned map's gap)."""
    x0, x1 = 2.6, 3.4
    return np.array([[0, 0, 6, 0], [6, 0, 6, 6], [6, 6, x1, 6], [x1, 6, x1, 9], [x1, 9, x0 + crack, 9],
                     [x0, 9, x0, 6], [x0, 6, 0, 6], [0, 6, 0, 0], [x0 - 2.0, 9.0 + crack, x0 + 2.0, 9.0 + crack]],
                    float)


def test_a_region_deep_in_a_narrow_slot_is_viewed_from_the_slot_mouth():
    segs = _slot_world()
    ng = NavGrid(rasterize(segs, 0.05), inflation=0.3)     # the 0.8 m slot is too narrow to enter
    cam = CameraModel(hfov=math.radians(58), max_range=4.0)
    wp = priority_waypoint(_region(2.8, 8.6), ng, cam, segs, robot_xy=(1.0, 1.0))
    assert wp is not None
    assert 2.6 < wp.x < 3.4 and wp.y < 6.0                 # in line with the slot, outside it
    assert math.hypot(wp.x - 2.8, wp.y - 8.6) <= 0.9 * 4.0 + 1e-9
    assert abs(wp.yaw - math.atan2(8.6 - wp.y, 2.8 - wp.x)) < 1e-9


def test_a_crack_between_map_lines_is_no_line_of_sight():
    # a room split by a wall at x = 3 with a 3 cm crack at y = 3: the west half sees the east half only through it
    segs = np.array([[0, 0, 6, 0], [6, 0, 6, 6], [6, 6, 0, 6], [0, 6, 0, 0], [3, 0, 3, 2.985], [3, 3.015, 3, 6]])
    ng = NavGrid(rasterize(segs, 0.05), inflation=0.3)
    cam = CameraModel(hfov=math.radians(58), max_range=4.0)
    assert priority_waypoint(_region(4.0, 3.0), ng, cam, segs, robot_xy=(1.0, 1.0)) is None
    through = priority_waypoint(_region(4.0, 3.0), ng, cam, segs, robot_xy=(1.0, 1.0), los_width=0.0)
    assert through is not None and through.x < 3.0 and abs(through.y - 3.0) < 0.1


def test_viewpoints_keep_a_margin_beyond_the_inflation():
    segs = _slot_world()
    ng = NavGrid(rasterize(segs, 0.05), inflation=0.3)
    cam = CameraModel(hfov=math.radians(58), max_range=4.0)
    for margin in (0.0, 0.1, 0.3):
        wp = priority_waypoint(_region(2.8, 8.6), ng, cam, segs, clearance_margin=margin)
        r, c = ng.world_to_cell(np.array([[wp.x, wp.y]]))
        assert ng.clearance[r[0], c[0]] >= 0.3 + margin
