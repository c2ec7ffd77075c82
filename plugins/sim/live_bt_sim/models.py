"""Default robot models close to the paper's robots (Toyota HSR, Unitree A1), for missions that omit them.

HSR: omnidirectional base ~0.3 m/s, radius ~0.25 m, Hokuyo UST-20LX (270 deg, 1081 beams, 20 m, ~1 cm
noise), head RGB-D camera ~58 deg. A1: legged ~0.6 m/s, half-length ~0.3 m, a 2D lidar (here 360 deg,
30 m) and a RealSense D435 RGB camera ~69 deg. Every field stays configurable from the mission YAML.
"""

from __future__ import annotations

import math
from dataclasses import replace
from typing import Any

from live_bt.robot import CameraModel, LidarModel, RobotModel


def default_model(kind: str) -> RobotModel:
    """The paper-like RobotModel of ``kind`` ('hsr' or 'a1')."""
    if kind == "hsr":
        return RobotModel(kind="hsr", footprint_radius=0.25, max_linear_speed=0.3, max_angular_speed=1.0,
                          lidar=LidarModel(fov=math.radians(270.0), beams=1081, range_max=20.0, noise_std=0.01,
                                           rate=10.0),
                          camera=CameraModel(hfov=math.radians(58.0), max_range=4.0, rate=5.0))
    if kind == "a1":
        return RobotModel(kind="a1", footprint_radius=0.3, max_linear_speed=0.6, max_angular_speed=1.0,
                          lidar=LidarModel(fov=2 * math.pi, beams=720, range_max=30.0, noise_std=0.02, rate=10.0),
                          camera=CameraModel(hfov=math.radians(69.0), max_range=4.0, rate=5.0))
    raise ValueError(f"no default model for robot kind '{kind}'; known: ['a1', 'hsr']")


def model_from_dict(data: dict[str, Any]) -> RobotModel:
    """A RobotModel whose unspecified fields default to the paper-like model of its ``kind``."""
    data = dict(data or {})
    kind = data.get("kind", "hsr")
    base = default_model(kind)
    given = RobotModel.from_dict(data)  # validates the keys
    lidar = replace(base.lidar, **{k: getattr(given.lidar, k) for k in (data.get("lidar") or {})})
    camera = replace(base.camera, **{k: getattr(given.camera, k) for k in (data.get("camera") or {})})
    top = {k: getattr(given, k) for k in data if k not in ("lidar", "camera")}
    return replace(base, **top, lidar=lidar, camera=camera)
