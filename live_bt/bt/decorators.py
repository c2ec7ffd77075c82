"""Decorators for mission YAML: py_trees' own, plus Timeout on the mission clock (sim or wall time)."""

from __future__ import annotations

from typing import Any

import py_trees
from py_trees.common import Status

from ..fields import Param
from .node_spec import register

Child = py_trees.behaviour.Behaviour


@register("Timeout", "decorator")
class MissionTimeout(py_trees.decorators.Decorator):
    """Fails (halting the child) when the child is still running after `duration` seconds of mission time.

    Like py_trees' Timeout, but on the mission clock, so it works in simulated time.
    """

    PARAMS = {"duration": Param("float", doc="seconds of mission time", minimum=0.0)}

    def __init__(self, name: str, ctx: Any, child: Child, duration: float):
        super().__init__(name=name, child=child)
        self.duration = duration
        self.clock = ctx.clock
        self.finish_time = 0.0

    def initialise(self) -> None:
        self.finish_time = self.clock.now() + self.duration

    def update(self) -> Status:
        if self.decorated.status == Status.RUNNING and self.clock.now() >= self.finish_time:
            self.feedback_message = "timed out"
            self.decorated.stop(Status.INVALID)   # halts the child: a navigation handle below is cancelled
            return Status.FAILURE
        return self.decorated.status


@register("Retry", "decorator")
class Retry(py_trees.decorators.Retry):
    """Re-runs a failing child: failure counts as running until the child has failed `num_failures` times."""

    PARAMS = {"num_failures": Param("int", doc="failures allowed before failing", minimum=1)}

    def __init__(self, name: str, ctx: Any, child: Child, num_failures: int):
        super().__init__(name, child, num_failures)


@register("Repeat", "decorator")
class Repeat(py_trees.decorators.Repeat):
    """Re-runs a succeeding child until it has succeeded `num_success` times (-1: forever); a failure fails it."""

    PARAMS = {"num_success": Param("int", doc="successes needed; -1 repeats forever", minimum=-1)}

    def __init__(self, name: str, ctx: Any, child: Child, num_success: int):
        super().__init__(name, child, num_success)


@register("OneShot", "decorator")
class OneShot(py_trees.decorators.OneShot):
    """Runs the child to completion once, then keeps returning that result. Policy on_success lets a failed child
    be retried."""

    PARAMS = {"policy": Param("choice", "on_completion", "which final status latches",
                              choices=("on_completion", "on_success"))}

    def __init__(self, name: str, ctx: Any, child: Child, policy: str = "on_completion"):
        super().__init__(name, child, py_trees.common.OneShotPolicy.ON_COMPLETION if policy == "on_completion"
                         else py_trees.common.OneShotPolicy.ON_SUCCESSFUL_COMPLETION)


class _ChildOnly:
    """py_trees' status-mapping decorators take (name, child): the robot context is not theirs to use."""

    def __init__(self, name: str, ctx: Any, child: Child):
        super().__init__(name, child)


@register("Inverter", "decorator")
class Inverter(_ChildOnly, py_trees.decorators.Inverter):
    """Swaps success and failure of the child."""


@register("FailureIsSuccess", "decorator")
class FailureIsSuccess(_ChildOnly, py_trees.decorators.FailureIsSuccess):
    """Reports the child's failure as success."""


@register("FailureIsRunning", "decorator")
class FailureIsRunning(_ChildOnly, py_trees.decorators.FailureIsRunning):
    """Reports the child's failure as running."""


@register("SuccessIsFailure", "decorator")
class SuccessIsFailure(_ChildOnly, py_trees.decorators.SuccessIsFailure):
    """Reports the child's success as failure."""


@register("SuccessIsRunning", "decorator")
class SuccessIsRunning(_ChildOnly, py_trees.decorators.SuccessIsRunning):
    """Reports the child's success as running."""


@register("RunningIsFailure", "decorator")
class RunningIsFailure(_ChildOnly, py_trees.decorators.RunningIsFailure):
    """Reports a running child as failure."""


@register("RunningIsSuccess", "decorator")
class RunningIsSuccess(_ChildOnly, py_trees.decorators.RunningIsSuccess):
    """Reports a running child as success."""
