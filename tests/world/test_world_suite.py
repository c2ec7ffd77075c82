"""The world suite (missions/worlds, docs/worlds.md): 7 locations, 3 initial conditions, 5 target pairs with
3 easy / 4 medium / 3 hard placements, placed by the placement rule and graded by the one difficulty rule."""

from __future__ import annotations

from collections import Counter

import numpy as np
import pytest

from live_bt.maps.visibility import outline_samples
from live_bt.world.difficulty import RULE, DifficultyRule, grade_world, suite_world_paths
from live_bt.world.loader import load_world

PATHS = suite_world_paths()
KINDS = {"Open Floor": 1, "Wall": 2, "Furniture": 1, "Corner": 1, "Slot": 2}
PAIR_CLASSES = [("easy", "medium"), ("easy", "hard"), ("medium", "hard"), ("easy", "medium"), ("medium", "hard")]


@pytest.fixture(scope="module", params=PATHS, ids=[p.parent.name for p in PATHS])
def world(request, shared_data):
    return load_world(request.param)

def test_the_suite_has_worlds():
    assert len(PATHS) >= 1, "missions/worlds has no world"

def test_counts_and_the_placement_mix(world):
    assert len(world.targets) == 7
    assert len(world.initial_conditions) == 3 and world.roles == ["a1", "hsr"]
    assert len(world.target_sets) == 5 and all(len(s) == 2 for s in world.target_sets)
    classes = [tuple(world.targets[n].difficulty for n in s) for s in world.target_sets]
    assert classes == PAIR_CLASSES
    placements = Counter(world.targets[n].difficulty for s in world.target_sets for n in s)
    assert placements == {"easy": 3, "medium": 4, "hard": 3}

def test_targets_are_placed_by_the_placement_rule(world):
    """Kinds by name in the counts of docs/worlds.md; 0.1 m from the lines stood against, open floor 1.2 m clear."""
    kinds = Counter()
    seg = world.map.segments
    for name in world.targets:
        (kind,) = [k for k in KINDS if name.endswith(k)]
        kinds[kind] += 1
        pts = outline_samples(world.target_polygon(name), 0.01, offset=0.0)
        gap = _distance(pts, seg)
        if kind == "Open Floor":
            assert gap >= 1.2, name
        else:
            assert gap == pytest.approx(0.1, abs=0.01), name
    assert kinds == KINDS

def test_declared_difficulty_is_the_rules_measurement(world):
    grades = grade_world(world)
    for name, g in grades.items():
        assert g.measured == g.declared, (name, round(g.seen_area, 2))

def test_classify_uses_the_absolute_thresholds():
    rule = DifficultyRule()
    assert (rule.easy_area, rule.hard_area, rule.seen_outline, rule.camera_range) == (12.0, 2.0, 0.25, 4.0)
    assert [rule.classify(a) for a in (0.0, 0.01, 1.99, 2.0, 11.99, 12.0, 50.0)] == \
        [None, "hard", "hard", "medium", "medium", "easy", "easy"]
    assert RULE.visibility_params((0.55, 0.35)).min_visible == pytest.approx(0.25 / 1.8)

def _distance(pts: np.ndarray, seg: np.ndarray) -> float:
    """Smallest distance from points (K, 2) to segments (N, 4)."""
    a, b = seg[None, :, :2], seg[None, :, 2:]
    ab = b - a
    t = np.clip(((pts[:, None, :] - a) * ab).sum(-1) / np.maximum((ab ** 2).sum(-1), 1e-18), 0.0, 1.0)
    return float(np.hypot(*(a + t[..., None] * ab - pts[:, None, :]).transpose(2, 0, 1)).min())
