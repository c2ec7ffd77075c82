"""The one builder of parameter dataclasses from YAML mappings (robot model, perception, team, plugins)."""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import pytest

from live_bt.dataclass_mapping import check_fields, dataclass_from_mapping
from live_bt.errors import InputError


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

    with pytest.raises(KeyError, match=r"unknown robot model parameter\(s\) \['lidar.fovv'\]"):
        RobotModel.from_dict({"lidar": {"fovv": 200}})
    live_bt_a1 = pytest.importorskip("live_bt_a1.carrot_planner")
    with pytest.raises(ValueError, match=r"unknown carrot planner parameter\(s\) \['look'\]"):
        live_bt_a1.CarrotParams.from_dict({"look": 1.0})
    assert live_bt_a1.CarrotParams.from_dict({"lookahead": 0.7}, max_vx=0.4) == live_bt_a1.CarrotParams(
        lookahead=0.7, max_vx=0.4)


@dataclass
class Sensor:
    fov: float = 1.0
    gain: float = 1.0


@dataclass
class Rig:
    sensor: Sensor = field(default_factory=Sensor)
    threshold: float = 0.5
    count: int = 1

    def __post_init__(self):
        if self.count < 1:
            raise InputError(f"must be >= 1, got {self.count}", key="count")


def test_nested_dataclasses_degrees_and_conversion():
    nested = {"sensor": Sensor}
    rig = dataclass_from_mapping(Rig, {"sensor": {"fov": 90, "gain": 2}, "count": 3}, "rig", nested=nested,
                                 degrees=("fov",), convert=lambda key, v, f: float(v) if f.name == "gain" else v)
    assert rig.sensor == Sensor(pytest.approx(math.pi / 2), 2.0) and isinstance(rig.sensor.gain, float)
    assert dataclass_from_mapping(Rig, {"sensor": {"fov": 1.5}}, "rig", nested=nested,
                                  degrees=("fov",)).sensor.fov == 1.5
    assert dataclass_from_mapping(Rig, {"sensor": None}, "rig", nested=nested).sensor == Sensor()
    with pytest.raises(InputError, match=r"m.yaml:3: 'sensor.fvo': unknown rig parameter\(s\) \['sensor.fvo'\]"):
        dataclass_from_mapping(Rig, {"sensor": {"fvo": 1}}, "rig", nested=nested, error=InputError, where="m.yaml:3")


def test_aliases_and_errors_name_the_key_and_location():
    aliases = {"distance": ("threshold", lambda d, data: 1.0 / float(d))}
    assert dataclass_from_mapping(Rig, {"distance": 4}, "rig", aliases=aliases).threshold == 0.25
    with pytest.raises(InputError, match=r"m.yaml:7: 'distance': give either distance or threshold, not both"):
        dataclass_from_mapping(Rig, {"distance": 4, "threshold": 1}, "rig", error=InputError, where="m.yaml:7",
                               aliases=aliases)
    with pytest.raises(InputError, match=r"m.yaml:7: 'distance': could not convert"):
        dataclass_from_mapping(Rig, {"distance": "far"}, "rig", error=InputError, where="m.yaml:7", aliases=aliases)
    with pytest.raises(InputError, match=r"m.yaml:8: 'count': must be >= 1"):   # __post_init__ gets the location
        dataclass_from_mapping(Rig, {"count": 0}, "rig", error=InputError, where="m.yaml:8")
    with pytest.raises(KeyError, match=r"valid: \['count', 'distance', 'sensor', 'threshold'\]"):
        dataclass_from_mapping(Rig, {"cuont": 1}, "rig", aliases=aliases)


def test_every_from_dict_names_the_key_and_location():
    from live_bt.perception.feature_classifier import ClassifierParams
    from live_bt.perception.region_tracker import RegionParams
    from live_bt.team.region_registry import RegistryParams
    from live_bt.team.search_map import SearchMapParams
    from live_bt.team.search_server import ServerConfig
    from live_bt.team.viewpoints import ViewpointParams

    cases = [(ClassifierParams, "classifier"), (RegionParams, "inspection region"), (SearchMapParams, "search map"),
             (ViewpointParams, "viewpoint")]
    for cls, what in cases:
        with pytest.raises(InputError, match=rf"m.yaml:5: 'bogus': unknown {what} parameter\(s\) \['bogus'\]"):
            cls.from_dict({"bogus": 1}, "m.yaml:5")
    with pytest.raises(InputError, match=r"'bogus': unknown server parameter\(s\) \['bogus'\]"):
        ServerConfig.from_dict({"bogus": 1})
    with pytest.raises(KeyError, match=r"unknown region registry parameter\(s\) \['bogus'\]"):
        RegistryParams.from_dict({"bogus": 1})
    with pytest.raises(InputError, match=r"m.yaml:5: 'ltf_max_distance': must be > 0"):
        ClassifierParams.from_dict({"ltf_max_distance": 0}, "m.yaml:5")
    with pytest.raises(InputError, match=r"m.yaml:5: 'sigma_s': could not convert"):
        ClassifierParams.from_dict({"sigma_s": "x"}, "m.yaml:5")
    with pytest.raises(InputError, match=r"m.yaml:9: 'camera.p_detect'"):
        SearchMapParams.from_dict({"camera": {"p_detect": "sure"}}, "m.yaml:9")


def test_sim_params_build_through_it():
    split_params = pytest.importorskip("live_bt_sim.config").split_params
    params, world = split_params({"drift": {"correction_tau": float("inf")}, "dt": 0.05, "freeze_at": 0}, "a1")
    assert params.drift.correction_tau == float("inf") and params.freeze_at == 0.0 and world == {"dt": 0.05}
    assert params.fall_hazard_per_m == 0.002                        # the kind's default
    from live_bt.errors import UnknownParameterError

    with pytest.raises(UnknownParameterError, match=r"\['tua'\]") as e:
        split_params({"drift": {"tua": 1}}, "hsr")
    assert e.value.key == "drift" and e.value.unknown == ["tua"]
    with pytest.raises(UnknownParameterError, match=r"valid: .*'dt'"):
        split_params({"dtt": 1}, "hsr")
    with pytest.raises(ValueError, match="sim parameter 'detector.p_max' must be a probability"):
        split_params({"detector": {"p_max": 2}}, "hsr")
    with pytest.raises(ValueError, match="sim parameter 'follower.face_travel' must be true or false"):
        split_params({"follower": {"face_travel": 1}}, "hsr")
    with pytest.raises(ValueError, match="sim parameter 'comms_timeout' must be > 0"):
        split_params({"comms_timeout": 0}, "hsr")
