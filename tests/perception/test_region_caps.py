"""Bounded region tracking: the tracker's region cap and pruning, the bucketed nearest-region search and the
per-scan LTF trees of the drift filter. Below the cap nothing changes (the shipped missions' seeded results
are compared by scripts/seeded_results.py)."""

from __future__ import annotations

import math

import numpy as np

from live_bt.geometry import Pose2D
from live_bt.perception.feature_classifier import DF, LTF, STF, Classification
from live_bt.perception.region_tracker import (
    InspectionRegion,
    RegionBuckets,
    RegionParams,
    RegionState,
    RegionTracker,
)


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
