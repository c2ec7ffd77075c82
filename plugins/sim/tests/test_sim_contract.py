"""The sim plugin keeps the RobotPlugin contract (live_bt.testing.contract), for both robot kinds, in a plain room."""

from __future__ import annotations

from live_bt_sim.models import default_model
from live_bt_sim.testing import quiet

from live_bt.clock import SimClock
from live_bt.robot import PluginContext
from live_bt.testing import RobotPluginContract
from live_bt.testing.worlds import room_world


class TestSimHsrContract(RobotPluginContract):
    plugin = "sim"
    model = default_model("hsr")
    params = quiet(start=[2.0, 4.0, 0.0])

    def context(self) -> PluginContext:
        return PluginContext(clock=SimClock(), world=room_world())


class TestSimA1Contract(TestSimHsrContract):
    model = default_model("a1")
