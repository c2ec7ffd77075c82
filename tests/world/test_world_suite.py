"""The world suite (missions/worlds, docs/worlds.md): 7 locations, 3 initial conditions, 5 target pairs with
3 easy / 4 medium / 3 hard placements, placed by the placement rule and graded by the one difficulty rule.
The worlds left out of the suite (missions/worlds/excluded: a class missing) get every check but the pairs."""

from __future__ import annotations

from collections import Counter

import numpy as np
import pytest

from live_bt.maps.visibility import outline_samples
from live_bt.world.difficulty import RULE, DifficultyRule, excluded_world_paths, grade_world, suite_world_paths
from live_bt.world.loader import load_world

PATHS = suite_world_paths()
EXCLUDED = excluded_world_paths()
PLACED = PATHS + EXCLUDED
KINDS = {"Open Floor": 1, "Wall": 2, "Furniture": 1, "Corner": 1, "Slot": 2}
PAIR_CLASSES = [("easy", "medium"), ("easy", "hard"), ("medium", "hard"), ("easy", "medium"), ("medium", "hard")]


@pytest.fixture(scope="module", params=PATHS, ids=[p.parent.name for p in PATHS])
def world(request, shared_data):
    return load_world(request.param)


@pytest.fixture(scope="module", params=PLACED, ids=[p.parent.name for p in PLACED])
def placed(request, shared_data):
    return load_world(request.param)


def test_the_suite_has_worlds():
    assert len(PATHS) >= 1, "missions/worlds has no world"
    assert len(PLACED) >= 3, "fewer than 3 worlds placed by the rule (suite and left out)"


def test_left_out_worlds_lack_a_class(placed):
    classes = {t.difficulty for t in placed.targets.values()}
    if placed.path in EXCLUDED:
        assert classes != {"easy", "medium", "hard"} and not placed.target_sets
    else:
        assert classes == {"easy", "medium", "hard"}


def test_counts(placed):
    assert len(placed.targets) == 7
    assert len(placed.initial_conditions) == 3 and placed.roles == ["a1", "hsr"]
    assert len(placed.clutter) == 4 and len(placed.people) == 2


def test_the_placement_mix(world):
    assert len(world.target_sets) == 5 and all(len(s) == 2 for s in world.target_sets)
    classes = [tuple(world.targets[n].difficulty for n in s) for s in world.target_sets]
    assert classes == PAIR_CLASSES
    placements = Counter(world.targets[n].difficulty for s in world.target_sets for n in s)
    assert placements == {"easy": 3, "medium": 4, "hard": 3}

def test_targets_are_placed_by_the_placement_rule(placed):
    """Kinds by name in the counts of docs/worlds.md; 0.1 m from the lines stood against, open floor 1.2 m clear;
    no two locations within 3 m."""
    world = placed
    kinds = Counter()
    seg = world.map.segments
    xy = np.array([[t.x, t.y] for t in world.targets.values()])
    spacing = np.hypot(*(xy[:, None] - xy[None]).transpose(2, 0, 1)) + 99 * np.eye(len(xy))
    assert spacing.min() >= 3.0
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

def test_declared_difficulty_is_the_rules_measurement(placed):
    grades = grade_world(placed)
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
