"""Core types: SE(2) algebra, LaserScan conventions, FoV shapes, plugin lookup errors."""

import math

import numpy as np
import pytest

from live_bt.errors import PluginNotFoundError
from live_bt.fov import camera_triangle, lidar_rectangle
from live_bt.geometry import Pose2D, wrap_angle
from live_bt.plugins import installed_plugins, load_plugin
from live_bt.robot import RobotModel
from live_bt.scan import LaserScan, beam_angles


def test_compose_inverse_is_identity():
    a = Pose2D(1.0, -2.0, 0.7)
    b = Pose2D(0.3, 0.4, -2.0)
    ab = a.compose(b)
    back = a.inverse().compose(ab)
    assert back.x == pytest.approx(b.x) and back.y == pytest.approx(b.y)
    assert wrap_angle(back.yaw - b.yaw) == pytest.approx(0.0, abs=1e-12)


def test_transform_points_rotates_then_translates():
    p = Pose2D(1.0, 2.0, math.pi / 2)
    out = p.transform_points(np.array([[1.0, 0.0]]))
    assert out[0] == pytest.approx([1.0, 3.0])


def test_scan_drops_min_and_max_range():
    s = LaserScan(angle_min=-0.1, angle_increment=0.1, range_min=0.1, range_max=5.0,
                  ranges=[0.05, 1.0, 5.0, np.nan])
    assert s.valid_mask().tolist() == [False, True, False, False]
    assert s.local_points()[0] == pytest.approx([1.0 * math.cos(0.0), 0.0])


def test_beam_angles_hokuyo():
    amin, inc = beam_angles(math.radians(270), 1081)
    assert amin == pytest.approx(-math.radians(135))
    assert inc == pytest.approx(math.radians(0.25))


def test_camera_triangle_contains_ahead_not_behind():
    tri = camera_triangle(Pose2D(0, 0, 0), math.radians(60), 4.0)
    assert tri.contains(np.array([[2.0, 0.0], [-1.0, 0.0], [2.0, 2.0]])).tolist() == [True, False, False]


def test_lidar_rectangle_follows_heading():
    rect = lidar_rectangle(Pose2D(0, 0, math.pi / 2), half_width=1.0, forward=3.0, backward=0.5)
    assert rect.contains(np.array([[0.0, 2.5], [0.0, -2.5]])).tolist() == [True, False]


def test_unknown_plugin_lists_installed():
    with pytest.raises(PluginNotFoundError) as e:
        load_plugin("simm")
    msg = str(e.value)
    assert "sim" in msg and "Did you mean 'sim'" in msg
    assert {"sim", "a1", "hsr"} <= set(installed_plugins())


def test_robot_model_rejects_unknown_keys_and_reads_degrees():
    m = RobotModel.from_dict({"max_linear_speed": 0.6, "camera": {"hfov": 69}})
    assert m.camera.hfov == pytest.approx(math.radians(69))
    with pytest.raises(KeyError, match="max_speed"):
        RobotModel.from_dict({"max_speed": 1.0})
