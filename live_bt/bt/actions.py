"""Action nodes: Stop, Wait, BackUp, RequestReplan, ReportFailure, and constant leaves for testing trees."""

from __future__ import annotations

from typing import Any

import py_trees
from py_trees.common import Status

from ..fields import Param
from ..geometry import Pose2D
from ..robot import FailureReason
from .nav_action import NavigationAction
from .node_spec import register


@register("Stop", "action")
class Stop(py_trees.behaviour.Behaviour):
    """Stop the robot now (cancels its current goal). Always SUCCESS."""

    def __init__(self, name: str, ctx: Any):
        super().__init__(name)
        self.ctx = ctx

    def update(self) -> Status:
        self.ctx.robot.stop()
        return Status.SUCCESS


@register("Wait", "action")
class Wait(py_trees.behaviour.Behaviour):
    """Wait `duration` seconds of mission time (RUNNING), then SUCCESS."""

    PARAMS = {"duration": Param("float", doc="seconds", minimum=0.0)}

    def __init__(self, name: str, ctx: Any, duration: float):
        super().__init__(name)
        self.ctx = ctx
        self.duration = duration
        self.until = 0.0

    def initialise(self) -> None:
        self.until = self.ctx.clock.now() + self.duration

    def update(self) -> Status:
        return Status.SUCCESS if self.ctx.clock.now() >= self.until else Status.RUNNING


@register("BackUp", "action")
class BackUp(NavigationAction):
    """Back up `distance` metres from the current pose (keeping the heading): SUCCESS when there, FAILURE if the
    move fails.

    FAILURE at once while the robot has no pose estimate.
    """

    PARAMS = {"distance": Param("float", 0.3, "metres", minimum=0.0)}

    def __init__(self, name: str, ctx: Any, distance: float = 0.3):
        super().__init__(name, ctx)
        self.distance = distance

    def goal(self) -> Pose2D | None:
        est = self.ctx.robot.pose()
        return None if est is None else est.pose.compose(Pose2D(-self.distance, 0.0, 0.0))


@register("RequestReplan", "action")
class RequestReplan(py_trees.behaviour.Behaviour):
    """Ask the search server for a new global plan from the current pose over what is not yet observed (this
    robot, or the whole team). FollowCoverage picks it up. SUCCESS."""

    PARAMS = {"team": Param("bool", False, "replan every robot, not only this one")}

    def __init__(self, name: str, ctx: Any, team: bool = False):
        super().__init__(name)
        self.ctx = ctx
        self.team = team

    def update(self) -> Status:
        robots = None if self.team else [self.ctx.name]
        self.ctx.server.request_replan(robots)
        self.ctx.event("replan requested" + (" for the team" if self.team else ""))
        return Status.SUCCESS


@register("ReportFailure", "action")
class ReportFailure(py_trees.behaviour.Behaviour):
    """Report this robot's failure to the search server (reason: `reason` when given, else the robot's own, else
    the last navigation failure, else unreachable), stop it and take it out of the mission. SUCCESS.

    Reported once: later ticks only return SUCCESS.
    """

    PARAMS = {"reason": Param("choice", None, "force this reason", choices=tuple(r.value for r in FailureReason))}

    def __init__(self, name: str, ctx: Any, reason: str | None = None):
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


class _Constant:
    """py_trees' constant leaves take only a name: the robot context is not theirs to use."""

    def __init__(self, name: str, ctx: Any):
        super().__init__(name)


@register("AlwaysSuccess", "action")
class AlwaysSuccess(_Constant, py_trees.behaviours.Success):
    """SUCCESS at once (for composing and testing trees)."""


@register("AlwaysFailure", "action")
class AlwaysFailure(_Constant, py_trees.behaviours.Failure):
    """FAILURE at once (for composing and testing trees)."""


@register("AlwaysRunning", "action")
class AlwaysRunning(_Constant, py_trees.behaviours.Running):
    """RUNNING forever (for composing and testing trees)."""
