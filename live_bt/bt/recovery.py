"""Recovery with Nav2 RecoveryNode semantics, and RoundRobin as Nav2's RoundRobinNode.

Recovery(number_of_retries=N) has two children, [main, recovery]. When main fails and fewer than N
recoveries have run, the recovery child is ticked; when it succeeds the count goes up and main is
ticked again in the same tick; when it fails Recovery fails. Main succeeding succeeds (and resets
the count). RoundRobin ticks one child per attempt, moving on after each completion, so repeated
recoveries cycle through back up / wait / replan.
"""

from __future__ import annotations

from typing import Any

import py_trees
from py_trees.common import Status

from ..fields import Param
from .node_spec import register


@register("Recovery", "composite", children=2)
class Recovery(py_trees.composites.Composite):
    """Nav2 RecoveryNode: children [main, recovery]. When main fails, run the recovery child and, if it succeeds,
    retry main; fail after `number_of_retries` recoveries or when the recovery fails. With `reset_on_progress` the
    count starts afresh whenever the robot reaches a goal, so a long coverage path gets Nav2's per-goal allowance
    at each waypoint.

    ``ctx`` may be None (no recovery count, no progress reset) when built by hand.
    """

    PARAMS = {"number_of_retries": Param("int", 1, "recoveries allowed before failing", minimum=0),
              "reset_on_progress": Param("bool", False, "reset the count when the robot reaches a waypoint")}

    def __init__(self, name: str, ctx: Any, children: list[py_trees.behaviour.Behaviour], number_of_retries: int = 1,
                 reset_on_progress: bool = False):
        super().__init__(name, children)
        if len(self.children) != 2:
            raise ValueError("Recovery takes exactly two children: [main, recovery]")
        self.number_of_retries = number_of_retries
        self.ctx = ctx
        self.reset_on_progress = reset_on_progress and ctx is not None
        self.retry_count = 0
        self.index = 0
        self._progress = 0

    def tick(self):
        if self.status != Status.RUNNING:
            self.retry_count = 0
            self.index = 0
            self._progress = self.ctx.progress if self.ctx is not None else 0
            self.initialise()
        if self.reset_on_progress and self.ctx.progress != self._progress:
            # main reached a goal since the last recovery: count afresh, as Nav2 does per navigation goal
            self._progress, self.retry_count = self.ctx.progress, 0
        while self.retry_count <= self.number_of_retries:
            child = self.children[self.index]
            self.current_child = child
            if self.index == 1 and self.ctx is not None:
                self.ctx.state = "recovering"
            yield from child.tick()
            status = child.status
            if status == Status.RUNNING:
                self.status = Status.RUNNING
                yield self
                return
            if self.index == 0:
                if status == Status.SUCCESS:
                    self.stop(Status.SUCCESS)
                    yield self
                    return
                if self.retry_count < self.number_of_retries:
                    self.index = 1             # main failed: recover, then retry main in this same tick
                    continue
                break
            if status == Status.SUCCESS:
                self.retry_count += 1
                if self.ctx is not None:
                    self.ctx.recoveries += 1
                self.index = 0
                continue
            break                              # the recovery itself failed
        self.stop(Status.FAILURE)
        yield self


@register("RoundRobin", "composite")
class RoundRobin(py_trees.composites.Composite):
    """Nav2 RoundRobinNode: each run ticks the next child in turn (wrapping), succeeding with the first that
    succeeds; fails when all fail in a row.

    The position is kept across runs (that is what makes repeated recoveries rotate) and reset by a halt.
    """

    def __init__(self, name: str, ctx: Any, children: list[py_trees.behaviour.Behaviour]):
        super().__init__(name, children)
        self.index = 0
        self.failed_in_row = 0

    def tick(self):
        if self.status != Status.RUNNING:
            self.failed_in_row = 0
            self.initialise()
        n = len(self.children)
        while n and self.failed_in_row < n:
            child = self.children[self.index]
            self.current_child = child
            yield from child.tick()
            status = child.status
            if status == Status.RUNNING:
                self.status = Status.RUNNING
                yield self
                return
            self.index = (self.index + 1) % n
            if status == Status.SUCCESS:
                self.failed_in_row = 0
                self.stop(Status.SUCCESS)
                yield self
                return
            self.failed_in_row += 1
        self.failed_in_row = 0
        self.stop(Status.FAILURE)
        yield self

    def terminate(self, new_status: Status) -> None:
        if new_status == Status.INVALID and self.status == Status.RUNNING:
            self.index = 0                     # halted while running (Nav2 halt resets the position)
