"""The one check that builds parameter dataclasses from YAML mappings (robot model, A1 carrot/safety/adapters)."""

from __future__ import annotations

from dataclasses import dataclass, field

import pytest

from live_bt.dataclass_mapping import check_fields, dataclass_from_mapping


@dataclass(frozen=True)
class Gains:
    kp: float
    ki: float = 0.0
    tags: list = field(default_factory=list)


def test_builds_with_defaults_under_data_and_extra_over_it():
    g = dataclass_from_mapping(Gains, {"kp": 2.0}, "gains", defaults={"kp": 1.0, "ki": 0.5}, extra={"tags": ["x"]})
    assert g == Gains(2.0, 0.5, ["x"])
    assert dataclass_from_mapping(Gains, None, "gains", defaults={"kp": 3.0}) == Gains(3.0)


def test_unknown_keys_are_named_with_the_valid_ones():
    with pytest.raises(KeyError, match=r"unknown gains parameter\(s\) \['kd', 'zz'\]; valid: \['ki', 'kp', 'tags'\]"):
        dataclass_from_mapping(Gains, {"kp": 1.0, "kd": 0.1, "zz": 0}, "gains")
    with pytest.raises(ValueError, match=r"unknown A1 'params' parameter\(s\) \['kd'\]"):
        check_fields(Gains, {"kd": 1}, "A1 'params'", ValueError)
    check_fields(Gains, {"kp": 1, "ki": 2}, "gains")                  # known keys pass


def test_not_a_mapping_and_missing_required_fields():
    with pytest.raises(ValueError, match="gains must be a mapping, got list"):
        dataclass_from_mapping(Gains, [("kp", 1.0)], "gains", error=ValueError)
    with pytest.raises(ValueError, match=r"gains needs \['kp'\]"):
        dataclass_from_mapping(Gains, {"ki": 1.0}, "gains", error=ValueError)


def test_the_robot_model_and_a1_configs_use_it():
    from live_bt.robot import RobotModel

    with pytest.raises(KeyError, match=r"unknown lidar parameter\(s\) \['fovv'\]"):
        RobotModel.from_dict({"lidar": {"fovv": 200}})
    live_bt_a1 = pytest.importorskip("live_bt_a1.carrot_planner")
    with pytest.raises(ValueError, match=r"unknown carrot planner parameter\(s\) \['look'\]"):
        live_bt_a1.CarrotParams.from_dict({"look": 1.0})
    assert live_bt_a1.CarrotParams.from_dict({"lookahead": 0.7}, max_vx=0.4) == live_bt_a1.CarrotParams(
        lookahead=0.7, max_vx=0.4)
