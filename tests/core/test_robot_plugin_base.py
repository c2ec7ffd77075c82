"""RobotPlugin's defaults: a plugin reports its terminal failure once, and healthy() follows it."""

from __future__ import annotations

from live_bt.clock import SimClock
from live_bt.geometry import Pose2D
from live_bt.robot import FailureReason, GoalHandle, RobotModel, RobotPlugin


class _Minimal(RobotPlugin):
    def __init__(self):
        self.name, self.model, self.clock = "m", RobotModel(), SimClock()

    def pose(self):
        return None

    def scan(self):
        return None

    def detections(self):
        return []

    def navigate(self, goal: Pose2D) -> GoalHandle:
        return GoalHandle(goal)

    def stop(self) -> None:
        pass


def test_healthy_follows_failure_by_default():
    robot = _Minimal()
    assert robot.healthy() and robot.failure() is None
    robot.failure = lambda: FailureReason.FELL          # a plugin overrides failure() only
    assert not robot.healthy()
