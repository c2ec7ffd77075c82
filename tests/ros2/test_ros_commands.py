"""`live-bt server|robot|sim-ros`: argument and mission errors, and the message without rclpy (no DDS started)."""

from __future__ import annotations

import sys

import pytest

from live_bt.cli import main


def test_unknown_robot_name_is_a_clear_error(capsys):
    pytest.importorskip("rclpy", reason="rclpy missing: pip install 'live-bt[ros]'")
    assert main(["robot", "live_short", "--name", "r2d2"]) == 2
    err = capsys.readouterr().err
    assert "robot 'r2d2' is not in mission 'live_short'" in err and "'a1', 'hsr'" in err


def test_sim_ros_needs_a_simulated_robot(capsys):
    pytest.importorskip("rclpy", reason="rclpy missing: pip install 'live-bt[ros]'")
    assert main(["sim-ros", "live_short", "--robot", "a1=hsr", "--robot", "hsr=hsr"]) == 2
    assert "nothing to simulate" in capsys.readouterr().err


def test_without_rclpy_the_commands_say_what_to_install(monkeypatch, capsys):
    monkeypatch.setitem(sys.modules, "rclpy", None)
    assert main(["server", "live_short"]) == 2
    assert "pip install 'live-bt[ros]'" in capsys.readouterr().err


def test_help_names_every_option(capsys):
    with pytest.raises(SystemExit) as exc:
        main(["robot", "--help"])
    assert exc.value.code == 0
    out = capsys.readouterr().out
    for opt in ("--name", "--clock", "--initial-condition", "--targets", "--time-limit", "--wait"):
        assert opt in out


@pytest.mark.parametrize("flag, value", [("--time-limit", "nan"), ("--time-limit", "-1"), ("--seed", "-3"),
                                         ("--initial-condition", "x")])
def test_the_ros_commands_check_run_flags_as_run_does(flag, value, capsys):
    with pytest.raises(SystemExit) as exc:
        main(["server", "live_short", flag, value])
    assert exc.value.code == 2 and f"argument {flag}" in capsys.readouterr().err
