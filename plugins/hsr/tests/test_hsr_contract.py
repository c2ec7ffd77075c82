"""The HSR plugin keeps the RobotPlugin contract (live_bt.testing.contract) over real DDS against a stand-in Nav2.

It needs rclpy and the private loopback namespace (scripts/private_net.sh): elsewhere every check skips, saying why.
"""

from __future__ import annotations

import time
import uuid

import pytest

from live_bt.clock import SimClock
from live_bt.geometry import Pose2D
from live_bt.robot import PluginContext, RobotModel, RobotPlugin
from live_bt.testing import RobotPluginContract
from live_bt.testing.ros_standins import StandInNavigator, need_private_dds

pytestmark = pytest.mark.ros


class TestHsrContract(RobotPluginContract):
    plugin = "hsr"
    model = RobotModel(kind="hsr")
    params = {"comms_lost_timeout": 2.0, "nav": "topic"}    # the stand-in serves the topic interface

    def setup_method(self) -> None:
        need_private_dds()
        self.robot_name = f"hsr_{uuid.uuid4().hex[:6]}"
        self.navigators: list[StandInNavigator] = []

    def teardown_method(self) -> None:
        for nav in self.navigators:
            nav.close()

    def context(self) -> PluginContext:
        self.navigators.append(StandInNavigator(f"/{self.robot_name}", start=Pose2D(1.0, 1.0, 0.0), speed=1.0))
        return PluginContext(clock=SimClock())

    def advance(self, robot: RobotPlugin, context: PluginContext, dt: float) -> None:
        self.navigators[-1].step(dt)
        time.sleep(0.005)   # let DDS deliver
        context.clock.advance(dt)
