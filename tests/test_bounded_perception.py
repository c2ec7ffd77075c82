"""Bounded LIVE structures: region caps and pruning in the tracker and the team registry, the bucketed
nearest-region search, per-scan LTF trees, the viewpoint cache and the server's skipped repeat offers.
Below their caps they change nothing (the shipped missions' seeded results are compared by
scripts/seeded_results.py)."""

from __future__ import annotations

import math

import numpy as np
from test_search_server import ClosedWorld, Region, est, make_server

from live_bt.clock import SimClock
from live_bt.coverage import RobotSpec
from live_bt.geometry import Pose2D
from live_bt.maps.convert import rasterize
from live_bt.maps.navgrid import NavGrid
from live_bt.perception.feature_classifier import DF, LTF, STF, Classification
from live_bt.perception.region_tracker import (
    InspectionRegion,
    RegionBuckets,
    RegionParams,
    RegionState,
    RegionTracker,
)
from live_bt.robot import CameraModel
from live_bt.team.region_registry import CLAIMED, INSPECTED, OPEN, RegionRegistry, RegistryParams
from live_bt.team.search_server import SearchServer, ServerConfig
from live_bt.team.viewpoints import ViewCache, priority_waypoint

ROOM = np.array([(0, 0, 10, 0), (10, 0, 10, 8), (10, 8, 0, 8), (0, 8, 0, 0)], dtype=float)


def sighting(rid: str, x: float, y: float, support: int = 3, state: str = "open", t: float = 0.0):
    return InspectionRegion(rid, x, y, support, t, t, RegionState(state))


def test_tracker_keeps_at_most_max_regions_dropping_finished_then_least_supported():
    tracker = RegionTracker(RegionParams(max_regions=5), id_prefix="t")
    tracker.merge([sighting(f"o{i}", 2.0 * i, 0.0, support=10 + i) for i in range(4)])
    tracker.merge([sighting("done", 0.0, 5.0, state="inspected")])
    assert len(tracker.regions) == 5 and tracker.prune() == []      # at the cap, nothing goes
    tracker.get("o3").state = RegionState.EXPIRED
    tracker.claim(tracker.get("o0").id, "a1")
    states = []
    for i in range(3):
        tracker.merge([sighting(f"n{i}", 2.0 * i, 9.0, support=20)])
        assert len(tracker.regions) == 5
        states.append({r.state for r in tracker.regions})
    assert RegionState.INSPECTED not in states[0] and RegionState.EXPIRED in states[0]   # inspected go first,
    assert RegionState.EXPIRED not in states[1]                                          # then expired,
    assert sorted(r.support for r in tracker.regions if r.state is RegionState.OPEN) == [12, 20, 20, 20]
    assert tracker.get("o0").state is RegionState.CLAIMED            # a claim is never dropped
    assert "o1" not in tracker._alias                                # a dropped region forgets its sources


def test_tracker_below_its_cap_prunes_nothing():
    tracker = RegionTracker(id_prefix="t")
    tracker.merge([sighting(f"o{i}", float(i), 0.0) for i in range(10)])
    before = [(r.id, r.x, r.y, r.support, r.state) for r in tracker.regions]
    assert tracker.prune() == []
    assert [(r.id, r.x, r.y, r.support, r.state) for r in tracker.regions] == before


def test_bucketed_nearest_region_is_the_brute_force_one():
    rng = np.random.default_rng(3)
    tracker = RegionTracker(RegionParams(max_regions=10_000), id_prefix="t")
    tracker.merge([sighting(f"s{i}", *rng.uniform(0, 6, 2), state=rng.choice(["open", "expired"]))
                   for i in range(300)])
    radius = tracker.params.association_radius
    for x, y in rng.uniform(-1, 7, (500, 2)):
        for states in ((RegionState.OPEN, RegionState.CLAIMED), (RegionState.EXPIRED,)):
            best, best_d = None, radius
            for r in tracker.regions:                       # the old linear scan, latest wins a tie
                if r.state in states and (d := math.hypot(r.x - x, r.y - y)) <= best_d:
                    best, best_d = r, d
            assert tracker._nearest(x, y, states) is best


def test_region_buckets_follow_moves_and_drops():
    b = RegionBuckets(0.6)
    b.put("a", 0.1, 0.1)
    b.put("b", 5.0, 5.0)
    assert b.near(0.0, 0.0) == ["a"]
    b.put("a", 5.1, 5.1)
    assert b.near(0.0, 0.0) == [] and b.near(5.0, 5.0) == ["a", "b"]     # order of creation, not of moves
    b.drop("b")
    assert b.near(5.0, 5.0) == ["a"] and len(b) == 1


def test_near_ltf_over_per_scan_trees_is_the_union_query():
    rng = np.random.default_rng(5)
    tracker = RegionTracker(RegionParams(ltf_scans=3, ltf_distance=0.1))
    scans = [rng.uniform(0, 4, (200, 2)) for _ in range(5)]
    for k, pts in enumerate(scans):
        c = Classification(pts, np.full(len(pts), LTF, dtype=np.uint8), np.arange(len(pts)), Pose2D(0, 0, 0), k)
        tracker.update(c, None, float(k))
    union = np.vstack(scans[-3:])
    q = rng.uniform(0, 4, (400, 2))
    brute = (np.hypot(q[:, None, 0] - union[None, :, 0], q[:, None, 1] - union[None, :, 1]) <= 0.1).any(axis=1)
    assert np.array_equal(tracker.near_ltf(q), brute)
    assert len(tracker._recent_ltf) == 3


def test_tracker_update_stays_bounded_on_a_cluttered_stream():
    """Unmapped points everywhere, scan after scan: the tracker holds its cap and still offers regions."""
    rng = np.random.default_rng(7)
    tracker = RegionTracker(RegionParams(max_regions=50, min_support=1), id_prefix="t")
    for k in range(40):
        pts = rng.uniform(0, 40, (60, 2))
        labels = np.where(rng.random(60) < 0.8, STF, DF).astype(np.uint8)
        tracker.update(Classification(pts, labels, np.arange(60), Pose2D(20, 20, 0), float(k)), None, float(k))
        assert len(tracker.regions) <= 50
    assert tracker.offered()


def test_registry_keeps_at_most_max_regions_and_never_drops_a_claim():
    reg = RegionRegistry(RegistryParams(max_regions=4))
    reg.merge("a1", [Region(f"r{i}", 2.0 * i, 0.0, support=5 + i) for i in range(4)], 0.0)
    first = reg.all()[0].id
    reg.claim(first, "a1", 0.0)
    reg.prune_seen(lambda xy: xy[:, 0] == 2.0)                     # the second one is seen: inspected
    reg.merge("hsr", [Region("h", 0.0, 9.0, support=50)], 1.0)
    assert len(reg) == 4
    assert reg.get(first).state == CLAIMED
    assert INSPECTED not in {r.state for r in reg}                 # finished regions go first
    reg.merge("hsr", [Region("h2", 4.0, 9.0, support=60)], 2.0)
    assert len(reg) == 4 and reg.get(first).state == CLAIMED
    assert min(r.support for r in reg if r.state == OPEN) > 6       # the least supported open region went


def test_view_cache_gives_the_uncached_viewpoint_and_is_bounded():
    grid = rasterize(ROOM, 0.1)
    ng = NavGrid(grid, 0.25)
    cam = CameraModel(hfov=math.radians(60), max_range=4.0)
    cache = ViewCache(size=3)
    field = ng.distance_field((1.0, 1.0))
    for i in range(6):
        region = Region(f"r{i}", 2.0 + i, 4.0)
        plain = priority_waypoint(region, ng, cam, ROOM, robot_xy=(1.0, 1.0))
        cached = priority_waypoint(region, ng, cam, ROOM, robot_xy=(1.0, 1.0), field=field, cache=cache)
        again = priority_waypoint(region, ng, cam, ROOM, robot_xy=(1.0, 1.0), field=field, cache=cache)
        assert plain == cached == again
        assert len(cache) <= 3


def test_offer_tries_at_most_offer_candidates_regions():
    team = [RobotSpec("a1", Pose2D(1, 1, 0), 0.5, 0.25), RobotSpec("hsr", Pose2D(11, 4, math.pi), 0.3, 0.25)]
    server = SearchServer(ClosedWorld(), team, ServerConfig(live=True, offer_candidates=2), SimClock(),
                          targets=["left"])
    server.observe("a1", est(2, 2.5), [], [Region(f"l{i}", 1.0 + i, 2.5) for i in range(4)], [])
    tried = []
    real = server._viewpoint_for
    server._viewpoint_for = lambda region, spec, pose: tried.append(region.id) or real(region, spec, pose)
    assert server.offer_region("hsr", Pose2D(11, 4, 0)) is None    # all on the other side of the wall
    assert len(tried) == 2


def test_a_failed_offer_is_not_searched_again_until_the_regions_change():
    team = [RobotSpec("a1", Pose2D(1, 1, 0), 0.5, 0.25), RobotSpec("hsr", Pose2D(11, 4, math.pi), 0.3, 0.25)]
    server = SearchServer(ClosedWorld(), team, ServerConfig(live=True), SimClock(), targets=["left"])
    server.observe("a1", est(2, 2.5), [], [Region("a", 3.0, 2.5)], [])
    calls = []
    real = server._path_distances
    server._path_distances = lambda *a: calls.append(1) or real(*a)
    assert server.offer_region("hsr", Pose2D(11, 4, 0)) is None
    assert server.offer_region("hsr", Pose2D(10.5, 4, 0)) is None
    assert len(calls) == 1                                         # the second offer was not searched
    server.observe("a1", est(2, 2.5), [], [Region("b", 9.0, 2.5)], [])
    offer = server.offer_region("hsr", Pose2D(10.5, 4, 0))         # a new region in its room: searched, offered
    assert len(calls) == 2 and offer is not None


def test_the_offered_viewpoint_is_the_one_from_the_exact_pose():
    """The offer ranks viewpoints by the path from the robot's own pose, not from the reused distance field."""
    server, _ = make_server()
    server.observe("a1", est(3, 2.5), [], [Region("a", 4.0, 2.5)], [])
    server.offer_region("a1", Pose2D(3.3, 2.4, 0))                 # keeps the field of (3.3, 2.4)
    server.release_region("a1", server.registry.all()[0].id, inspected=False)
    pose = Pose2D(3.0, 2.5, 0)
    offer = server.offer_region("a1", pose)
    region = server.registry.get(offer.region_id)
    expect = priority_waypoint(region, server.navgrid, team_camera(server), server.segments, robot_xy=(3.0, 2.5))
    assert offer.pose == expect


def team_camera(server):
    return server.robots["a1"].spec.camera
