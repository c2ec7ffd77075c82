"""benchmarks/bumps_per_world.py's statistics: exact Poisson intervals and the test of a rate ratio above 2."""

from __future__ import annotations

import importlib.util
import json
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]


def load():
    spec = importlib.util.spec_from_file_location("bumps_per_world", ROOT / "benchmarks" / "bumps_per_world.py")
    assert spec is not None and spec.loader is not None
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def test_poisson_interval_is_garwoods():
    b = load()
    assert b.poisson_interval(0) == pytest.approx((0.0, 3.689), abs=1e-3)     # the "rule of three" bound
    assert b.poisson_interval(5) == pytest.approx((1.623, 11.668), abs=1e-3)


def test_a_rate_ratio_above_two_is_found_only_with_enough_bumps():
    b = load()
    assert b.more_than_ratio_p(0, 1000, 0, 1000, 2.0) == 1.0
    assert b.more_than_ratio_p(5, 1000, 0, 1000, 2.0) > 0.05          # 5 against 0: not enough to tell
    assert b.more_than_ratio_p(40, 1000, 5, 1000, 2.0) < 0.01          # 8x over the same distance
    assert b.more_than_ratio_p(20, 1000, 10, 1000, 2.0) > 0.4          # exactly 2x: no evidence of more


def test_collect_counts_hsr_bumps_and_metres_per_world_and_setting(tmp_path):
    b = load()
    for k, bumped in enumerate([True, False]):
        trial = tmp_path / "trials" / "live" / f"t{k}"
        trial.mkdir(parents=True)
        fails = [{"robot": "hsr", "kind": "hsr", "reason": "bumped"}] if bumped else []
        trial.joinpath("result.json").write_text(json.dumps({
            "world": "w", "setting": "live", "failure_mode": "HSR Navigation Failure" if bumped else None,
            "robots": {"hsr": {"kind": "hsr", "path_length_true_m": 50.0},
                       "a1": {"kind": "a1", "path_length_true_m": 80.0}},
            "robot_failures": fails}))
    cell = b.collect(tmp_path)[("w", "live")]
    assert (cell["trials"], cell["bumps"], cell["metres"], cell["nav_failures"]) == (2, 1, 100.0, 1)
