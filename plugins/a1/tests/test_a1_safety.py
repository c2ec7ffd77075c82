"""The A1 safety layer: clamps under hostile input and config, stale odometry and lost link give zero, e-stop."""

from __future__ import annotations

import math

import pytest
from live_bt_a1.carrot_planner import HARDWARE_CEILINGS, CarrotParams
from live_bt_a1.plugin import A1Params
from live_bt_a1.safety import STALE_TIMEOUT_CEILING, SafetyLayer, SafetyLimits

from live_bt.errors import UnknownParameterError

DT = 0.05


def test_hostile_commands_are_clamped_in_speed_and_acceleration():
    lim = SafetyLimits()
    s = SafetyLayer(lim)
    t = 0.0
    last = (0.0, 0.0, 0.0)
    for k in range(100):
        t = k * DT
        sign = 1 if k % 7 < 4 else -1
        cmd = s.command(sign * 1e9, -sign * 1e9, sign * 1e9, t, odom_stamp=t)
        assert abs(cmd[0]) <= lim.max_vx and abs(cmd[1]) <= lim.max_vy and abs(cmd[2]) <= lim.max_wz
        assert abs(cmd[0] - last[0]) <= lim.max_ax * DT + 1e-12
        assert abs(cmd[1] - last[1]) <= lim.max_ay * DT + 1e-12
        assert abs(cmd[2] - last[2]) <= lim.max_aw * DT + 1e-12
        last = cmd
    # ramped up to the limit after enough steps of the same sign
    s2 = SafetyLayer(lim)
    for k in range(40):
        cmd = s2.command(5.0, 0.0, 0.0, k * DT, odom_stamp=k * DT)
    assert cmd[0] == pytest.approx(lim.max_vx)


def test_first_command_from_rest_is_one_acceleration_step():
    s = SafetyLayer(SafetyLimits())
    assert s.command(0.6, 0.0, 1.0, 10.0, odom_stamp=10.0) == pytest.approx((1.0 * DT, 0.0, 2.0 * DT))


def test_a_long_gap_does_not_allow_a_jump():
    s = SafetyLayer(SafetyLimits())
    s.command(0.05, 0.0, 0.0, 0.0, odom_stamp=0.0)
    cmd = s.command(0.6, 0.0, 0.0, 100.0, odom_stamp=100.0)
    assert cmd[0] <= 0.05 + 1.0 * 10 * DT + 1e-12


@pytest.mark.parametrize("bad", [math.nan, math.inf, -math.inf])
def test_non_finite_command_gives_zero(bad):
    s = SafetyLayer()
    s.command(0.3, 0.0, 0.0, 0.0, odom_stamp=0.0)
    assert s.command(bad, 0.0, 0.0, DT, odom_stamp=DT) == (0.0, 0.0, 0.0)
    assert s.zeroed["nonfinite"] == 1


def test_stale_odometry_gives_zero_at_once():
    lim = SafetyLimits(stale_timeout=0.25)
    s = SafetyLayer(lim)
    t = 0.0
    for k in range(20):
        t = k * DT
        s.command(0.6, 0.0, 0.0, t, odom_stamp=t)
    assert s.last[0] > 0.5
    # odometry stopped at t; fresh enough up to the timeout, zero after it
    assert s.command(0.6, 0.0, 0.0, t + 0.2, odom_stamp=t)[0] > 0.5
    assert s.command(0.6, 0.0, 0.0, t + 0.3, odom_stamp=t) == (0.0, 0.0, 0.0)
    assert s.command(0.6, 0.0, 0.0, t + 0.35, odom_stamp=None) == (0.0, 0.0, 0.0)
    assert s.zeroed["stale"] == 2
    # fresh again: ramps up from zero, not back to the old speed
    assert s.command(0.6, 0.0, 0.0, t + 0.4, odom_stamp=t + 0.4)[0] == pytest.approx(1.0 * DT)


def test_lost_link_gives_zero():
    s = SafetyLayer()
    s.command(0.3, 0.0, 0.0, 0.0, odom_stamp=0.0)
    assert s.command(0.3, 0.0, 0.0, DT, odom_stamp=DT, link_alive=False) == (0.0, 0.0, 0.0)


def test_estop_latches_zero_until_reset():
    s = SafetyLayer()
    for k in range(10):
        s.command(0.6, 0.0, 0.0, k * DT, odom_stamp=k * DT)
    assert s.estop() == (0.0, 0.0, 0.0)
    for k in range(10, 20):
        assert s.command(0.6, 0.0, 0.0, k * DT, odom_stamp=k * DT) == (0.0, 0.0, 0.0)
    s.reset_estop()
    assert s.command(0.6, 0.0, 0.0, 1.0, odom_stamp=1.0)[0] > 0


def test_stop_is_immediate_even_at_full_speed():
    s = SafetyLayer()
    for k in range(30):
        s.command(0.6, 0.0, 0.0, k * DT, odom_stamp=k * DT)
    assert s.command(0.0, 0.0, 0.0, 30 * DT, odom_stamp=30 * DT) == (0.0, 0.0, 0.0)


@pytest.mark.parametrize("key", sorted(HARDWARE_CEILINGS))
def test_limits_above_ceiling_refused(key):
    with pytest.raises(ValueError, match=key):
        SafetyLimits(**{key: HARDWARE_CEILINGS[key] + 0.1})


def test_stale_timeout_cannot_be_disabled():
    for bad in (0.0, -1.0, math.inf, STALE_TIMEOUT_CEILING * 2, None):
        with pytest.raises(ValueError, match="stale_timeout"):
            SafetyLimits(stale_timeout=bad)


def test_no_config_key_turns_safety_off():
    with pytest.raises(UnknownParameterError, match="enabled"):
        SafetyLimits.from_dict({"enabled": False})
    with pytest.raises(UnknownParameterError, match="safety"):
        A1Params.from_dict({"safety": {"enabled": False}})
    with pytest.raises(ValueError, match="stale_timeout"):
        A1Params.from_dict({"stale_timeout": 100.0})
    with pytest.raises(ValueError, match="stale_timeout"):
        SafetyLimits.from_planner(CarrotParams(), stale_timeout=100.0)


def test_safety_limits_follow_planner():
    p = CarrotParams(max_vx=0.4, max_wz=0.5)
    lim = SafetyLimits.from_planner(p, stale_timeout=0.3)
    assert (lim.max_vx, lim.max_wz, lim.stale_timeout) == (0.4, 0.5, 0.3)
