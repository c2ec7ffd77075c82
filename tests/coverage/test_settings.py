"""The planner settings are defined once: schema, planner, server and bench use the same tuple."""

from live_bt.coverage import baseline, planner, settings
from live_bt.experiment import cli, harness, report
from live_bt.mission import schema
from live_bt.team import search_server


def test_planner_settings_are_one_object():
    assert schema.SETTINGS is planner.SETTINGS is baseline.SETTINGS is search_server.SETTINGS is settings.SETTINGS
    assert schema.PLANNER["setting"].choices is settings.SETTINGS


def test_bench_settings_extend_the_planner_settings():
    assert harness.SETTINGS[:2] == settings.SETTINGS
    assert harness.SETTINGS[2:] == ("live", "live_realloc")
    assert cli.SETTINGS is harness.SETTINGS is report.SETTINGS
