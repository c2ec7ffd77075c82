"""Action nodes: Stop, Wait, BackUp, RequestReplan, ReportFailure, and constant leaves for testing trees."""

from __future__ import annotations

import py_trees
from py_trees.common import Status

from ..geometry import Pose2D
from ..mission.fields import Param
from ..robot import FailureReason, NavStatus
from .coverage_nodes import _Navigating
from .registry import register


class StopRobot(py_trees.behaviour.Behaviour):
    def __init__(self, name: str, ctx):
        super().__init__(name)
        self.ctx = ctx

    def update(self) -> Status:
        self.ctx.robot.stop()
        return Status.SUCCESS


@register("Stop", "action", "Stop the robot now (cancels its current goal). Always SUCCESS.")
def _stop(name, params, children, ctx):
    return StopRobot(name, ctx)


class Wait(py_trees.behaviour.Behaviour):
    """RUNNING for ``duration`` seconds of mission time, then SUCCESS."""

    def __init__(self, name: str, ctx, duration: float):
        super().__init__(name)
        self.ctx = ctx
        self.duration = duration
        self.until = 0.0

    def initialise(self) -> None:
        self.until = self.ctx.clock.now() + self.duration

    def update(self) -> Status:
        self.ctx.current_node = self.name
        return Status.SUCCESS if self.ctx.clock.now() >= self.until else Status.RUNNING


@register("Wait", "action", "Wait `duration` seconds of mission time (RUNNING), then SUCCESS.",
          {"duration": Param("float", doc="seconds", minimum=0.0)})
def _wait(name, params, children, ctx):
    return Wait(name, ctx, params["duration"])


class BackUp(_Navigating):
    """Drive ``distance`` metres straight back from the current pose, keeping the heading."""

    def __init__(self, name: str, ctx, distance: float):
        super().__init__(name, ctx)
        self.distance = distance

    def initialise(self) -> None:
        self.handle = None

    def update(self) -> Status:
        self.ctx.current_node = self.name
        if self.handle is None:
            est = self.ctx.robot.pose()
            if est is None:
                return Status.FAILURE
            self._drive(est.pose.compose(Pose2D(-self.distance, 0.0, 0.0)))
        status = self.handle.status
        if status is NavStatus.RUNNING:
            return Status.RUNNING
        self.handle = None
        return Status.SUCCESS if status is NavStatus.SUCCEEDED else Status.FAILURE


@register("BackUp", "action", "Back up `distance` metres from the current pose (keeping the heading): SUCCESS when "
          "there, FAILURE if the move fails.", {"distance": Param("float", 0.3, "metres", minimum=0.0)})
def _backup(name, params, children, ctx):
    return BackUp(name, ctx, params["distance"])


class RequestReplan(py_trees.behaviour.Behaviour):
    def __init__(self, name: str, ctx, team: bool):
        super().__init__(name)
        self.ctx = ctx
        self.team = team

    def update(self) -> Status:
        robots = None if self.team else [self.ctx.name]
        self.ctx.server.request_replan(robots)
        self.ctx.event("replan requested" + (" for the team" if self.team else ""))
        return Status.SUCCESS


@register("RequestReplan", "action", "Ask the search server for a new global plan from the current pose over what "
          "is not yet observed (this robot, or the whole team). FollowCoverage picks it up. SUCCESS.",
          {"team": Param("bool", False, "replan every robot, not only this one")})
def _replan(name, params, children, ctx):
    return RequestReplan(name, ctx, params["team"])


class ReportFailure(py_trees.behaviour.Behaviour):
    """Tell the server this robot is out (with the reason), stop it, and mark it failed. SUCCESS."""

    def __init__(self, name: str, ctx, reason: str | None):
        super().__init__(name)
        self.ctx = ctx
        self.reason = FailureReason(reason) if reason else None

    def update(self) -> Status:
        ctx = self.ctx
        reason = self.reason or ctx.robot.failure() or ctx.last_failure or FailureReason.UNREACHABLE
        if not ctx.failed:
            ctx.robot.stop()
            ctx.server.report_failure(ctx.name, reason)
            ctx.failed = True
            ctx.last_failure = reason
            ctx.state = "failed"
            ctx.event(f"reported failure: {reason}")
        return Status.SUCCESS


@register("ReportFailure", "action", "Report this robot's failure to the search server (reason: the robot's own, "
          "else the last navigation failure, else `reason`), stop it and take it out of the mission. SUCCESS.",
          {"reason": Param("choice", None, "force this reason", choices=tuple(r.value for r in FailureReason))})
def _report(name, params, children, ctx):
    return ReportFailure(name, ctx, params["reason"])


@register("AlwaysSuccess", "action", "SUCCESS at once (for composing and testing trees).")
def _success(name, params, children, ctx):
    return py_trees.behaviours.Success(name)


@register("AlwaysFailure", "action", "FAILURE at once (for composing and testing trees).")
def _failure(name, params, children, ctx):
    return py_trees.behaviours.Failure(name)


@register("AlwaysRunning", "action", "RUNNING forever (for composing and testing trees).")
def _running(name, params, children, ctx):
    return py_trees.behaviours.Running(name)
