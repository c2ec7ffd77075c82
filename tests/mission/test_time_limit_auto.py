"""``run.time_limit: auto``: the mission's time limit follows the team plan's makespan; numbers still work."""

from __future__ import annotations

import pytest

from live_bt.coverage import makespan_of
from live_bt.executive.mission_run import prepare_run
from live_bt.mission.loader import AUTO_FACTOR, AUTO_FLOOR, AUTO_MARGIN, load_mission, shipped_missions
from live_bt.mission.problems import ValidationFailed


def mission_with(tmp_path, run: str):
    path = tmp_path / "m.yaml"
    path.write_text(f"include: [{shipped_missions()['live_short']}]\nrun: {run}\n")
    return load_mission(path)


def test_auto_is_accepted_and_follows_the_makespan(tmp_path):
    m = mission_with(tmp_path, "{time_limit: auto}")
    assert m.auto_time_limit and m.run["time_limit"] == "auto"
    assert m.time_limit(100.0) == AUTO_FLOOR
    assert m.time_limit(1293.0) == pytest.approx(AUTO_FACTOR * 1293.0 + AUTO_MARGIN)


def test_explicit_numbers_still_work(tmp_path):
    m = mission_with(tmp_path, "{time_limit: 120}")
    assert not m.auto_time_limit and m.time_limit(5000.0) == 120.0


def test_a_misspelt_word_is_an_error_naming_auto(tmp_path):
    with pytest.raises(ValidationFailed) as exc:
        mission_with(tmp_path, "{time_limit: autp}")
    text = str(exc.value)
    assert "run.time_limit" in text and "'auto'" in text and "Did you mean 'auto'?" in text


def test_a_run_with_auto_uses_the_plan(tmp_path):
    run = prepare_run(mission_with(tmp_path, "{time_limit: auto}"))
    try:
        span = makespan_of(run.server.initial_plans())
        assert span > 0
        assert run.time_limit == max(AUTO_FLOOR, AUTO_FACTOR * span + AUTO_MARGIN)
    finally:
        run.close()
