"""Decorators for mission YAML: py_trees' own, plus Timeout on the mission clock (sim or wall time)."""

from __future__ import annotations

import py_trees
from py_trees.common import Status

from ..mission.fields import Param
from .registry import register


class MissionTimeout(py_trees.decorators.Decorator):
    """Like py_trees' Timeout, but reads the mission clock so it works in simulated time."""

    def __init__(self, name: str, child: py_trees.behaviour.Behaviour, duration: float, clock):
        super().__init__(name=name, child=child)
        self.duration = duration
        self.clock = clock
        self.finish_time = 0.0

    def initialise(self) -> None:
        self.finish_time = self.clock.now() + self.duration

    def update(self) -> Status:
        if self.decorated.status == Status.RUNNING and self.clock.now() >= self.finish_time:
            self.feedback_message = "timed out"
            self.decorated.stop(Status.INVALID)   # halts the child: a navigation handle below is cancelled
            return Status.FAILURE
        return self.decorated.status


@register("Timeout", "decorator", "Fails (halting the child) when the child is still running after `duration` "
          "seconds of mission time.", {"duration": Param("float", doc="seconds of mission time", minimum=0.0)},
          children="one")
def _timeout(name, params, children, ctx):
    return MissionTimeout(name, children[0], params["duration"], ctx.clock)


@register("Retry", "decorator", "Re-runs a failing child: failure counts as running until the child has failed "
          "`num_failures` times.", {"num_failures": Param("int", doc="failures allowed before failing", minimum=1)},
          children="one")
def _retry(name, params, children, ctx):
    return py_trees.decorators.Retry(name, children[0], params["num_failures"])


@register("Repeat", "decorator", "Re-runs a succeeding child until it has succeeded `num_success` times "
          "(-1: forever); a failure fails it.",
          {"num_success": Param("int", doc="successes needed; -1 repeats forever", minimum=-1)}, children="one")
def _repeat(name, params, children, ctx):
    return py_trees.decorators.Repeat(name, children[0], params["num_success"])


@register("Inverter", "decorator", "Swaps success and failure of the child.", children="one")
def _inverter(name, params, children, ctx):
    return py_trees.decorators.Inverter(name, children[0])


@register("OneShot", "decorator", "Runs the child to completion once, then keeps returning that result. "
          "Policy on_success lets a failed child be retried.",
          {"policy": Param("choice", "on_completion", "which final status latches",
                           choices=("on_completion", "on_success"))}, children="one")
def _oneshot(name, params, children, ctx):
    policy = (py_trees.common.OneShotPolicy.ON_COMPLETION if params["policy"] == "on_completion"
              else py_trees.common.OneShotPolicy.ON_SUCCESSFUL_COMPLETION)
    return py_trees.decorators.OneShot(name, children[0], policy)


def _simple(type_name: str, cls, doc: str) -> None:
    register(type_name, "decorator", doc, children="one")(lambda name, params, children, ctx: cls(name, children[0]))


_simple("FailureIsSuccess", py_trees.decorators.FailureIsSuccess, "Reports the child's failure as success.")
_simple("FailureIsRunning", py_trees.decorators.FailureIsRunning, "Reports the child's failure as running.")
_simple("SuccessIsFailure", py_trees.decorators.SuccessIsFailure, "Reports the child's success as failure.")
_simple("SuccessIsRunning", py_trees.decorators.SuccessIsRunning, "Reports the child's success as running.")
_simple("RunningIsFailure", py_trees.decorators.RunningIsFailure, "Reports a running child as failure.")
_simple("RunningIsSuccess", py_trees.decorators.RunningIsSuccess, "Reports a running child as success.")
