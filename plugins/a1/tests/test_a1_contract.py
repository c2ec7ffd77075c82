"""The A1 plugin keeps the RobotPlugin contract (live_bt.testing.contract) on its CAN adapter against the emulator."""

from __future__ import annotations

import uuid

from live_bt.robot import RobotModel
from live_bt.testing import RobotPluginContract


class TestA1OnEmulatedCan(RobotPluginContract):
    plugin = "a1"
    model = RobotModel(kind="a1", footprint_radius=0.3, max_linear_speed=0.6, max_angular_speed=1.0)
    dt = 0.01

    def setup_method(self) -> None:
        # a private virtual CAN channel per test: no frames from an earlier robot's base
        self.params = {"start": [1.0, 2.0, 0.0], "emulator": True,
                       "can": {"interface": "virtual", "channel": f"a1-contract-{uuid.uuid4().hex[:8]}"}}
