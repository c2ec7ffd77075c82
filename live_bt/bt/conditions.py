"""Condition nodes: checks that return SUCCESS or FAILURE in one tick and never run."""

from __future__ import annotations

import py_trees
from py_trees.common import Status

from .registry import register


class _Condition(py_trees.behaviour.Behaviour):
    def __init__(self, name: str, ctx, check):
        super().__init__(name)
        self.ctx = ctx
        self.check = check

    def update(self) -> Status:
        return Status.SUCCESS if self.check(self.ctx) else Status.FAILURE


@register("AllTargetsFound", "condition", "SUCCESS once the search server has every target of the run.")
def _all_found(name, params, children, ctx):
    return _Condition(name, ctx, lambda c: c.server.done())


@register("RobotHealthy", "condition", "SUCCESS while the robot has not failed for good (fell, e-stopped, lost) "
          "and has not reported a failure.")
def _healthy(name, params, children, ctx):
    return _Condition(name, ctx, lambda c: not c.failed and c.robot.healthy())


@register("RegionAvailable", "condition", "SUCCESS while the waypoint manager holds a priority waypoint (an "
          "inspection region the server assigned to this robot, at most one per min_priority_interval).")
def _region(name, params, children, ctx):
    return _Condition(name, ctx, lambda c: c.waypoints.has_priority)
