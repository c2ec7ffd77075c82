"""The plugin contract kit: a plugin that keeps the contract passes every check, and each kind of breach is caught
by the check named for it (the shipped plugins run the kit in plugins/*/tests/, the third-party fixture plugin in
tests/core/test_plugin_discovery.py)."""

from __future__ import annotations

import time

import pytest

from live_bt.errors import UnknownParameterError
from live_bt.geometry import Pose2D
from live_bt.robot import FailureReason, NavStatus, RobotPlugin
from live_bt.testing import ContractViolation, FakeHandle, FakeRobot, RobotPluginContract, check_robot_plugin
from live_bt.testing.contract import CHECKS


class KeepsTheContract(FakeRobot):
    """FakeRobot as an entry point would build it: (name, model, params, context), refusing unknown params."""

    def __init__(self, name, model, params, context):
        if unknown := set(params) - {"speed"}:
            raise UnknownParameterError(unknown, ["speed"], "fake")
        super().__init__(name, context.clock, speed=params.get("speed", 1.0), model=model)

    def close(self) -> None:
        self.closed = True


class AcceptsAnything(KeepsTheContract):
    def __init__(self, name, model, params, context):
        super().__init__(name, model, {}, context)


class Blocks(KeepsTheContract):
    def navigate(self, goal: Pose2D) -> FakeHandle:
        time.sleep(0.3)
        return super().navigate(goal)


class IgnoresCancel(FakeHandle):
    def cancel(self) -> None:
        pass


class CannotCancel(KeepsTheContract):
    def navigate(self, goal: Pose2D) -> FakeHandle:
        h = IgnoresCancel(goal, self.clock.now())
        self.handles.append(h)
        return h

    def stop(self) -> None:
        pass


class CancelOverwrites(FakeHandle):
    def cancel(self) -> None:
        self._status, self._reason = NavStatus.CANCELLED, FailureReason.CANCELLED


class RewritesOutcomes(KeepsTheContract):
    def navigate(self, goal: Pose2D) -> FakeHandle:
        h = CancelOverwrites(goal, self.clock.now())
        self.handles.append(h)
        return h


class SaysHealthyWhenFailed(KeepsTheContract):
    def failure(self):
        return "fell"


class NotAPlugin:
    pass


class TestFakeRobotKeepsTheContract(RobotPluginContract):
    plugin = KeepsTheContract


def test_check_robot_plugin_runs_every_check_of_the_contract_class():
    assert check_robot_plugin(KeepsTheContract, params={"speed": 2.0}) == CHECKS
    assert len(CHECKS) == 11 and all(hasattr(TestFakeRobotKeepsTheContract, c) for c in CHECKS)


@pytest.mark.parametrize("plugin, check, rule", [
    (AcceptsAnything, "test_an_unknown_parameter_is_refused", "accepted the unknown parameter"),
    (Blocks, "test_no_method_blocks", "navigate() took"),
    (CannotCancel, "test_cancel_ends_a_running_goal_as_cancelled", "cancel() left the goal running"),
    (CannotCancel, "test_stop_cancels_the_current_goal", "stop() left the current goal running"),
    (RewritesOutcomes, "test_navigate_returns_a_handle_whose_first_outcome_stands",
     "the outcome succeeded (None) became cancelled"),
    (SaysHealthyWhenFailed, "test_healthy_and_failure_agree", "not a FailureReason"),
    (NotAPlugin, "test_entry_point_names_a_robot_plugin_class", "is not a RobotPlugin subclass"),
])
def test_each_breach_is_caught_by_its_check(plugin, check, rule):
    with pytest.raises(ContractViolation) as e:
        check_robot_plugin(plugin, settle=2.0, call_limit=0.2)
    lines = [line.strip() for line in str(e.value).splitlines()[1:]]
    assert any(line.startswith(f"{check}: ") and rule in line for line in lines), str(e.value)


def test_an_abstract_plugin_class_names_what_it_leaves_out():
    class Half(RobotPlugin):
        def pose(self):
            return None

    with pytest.raises(ContractViolation, match=r"leaves abstract methods unimplemented: \['detections'"):
        check_robot_plugin(Half)


def test_an_unknown_entry_point_name_is_a_violation():
    with pytest.raises(ContractViolation, match="no robot plugin named 'no_such_robot'"):
        check_robot_plugin("no_such_robot")
