"""NavigationAction: the one base of nodes that drive the robot, owning its navigation handle (Nav2's BtActionNode).

The base sends ``goal()``, polls the handle every tick, hands the outcome to ``on_success()``,
``on_failure(reason)`` or ``on_cancelled()`` and forgets the handle; halting the node (terminate
with INVALID) cancels a running goal and calls ``on_halted()``. A subclass says only where to go
and what an outcome means.
"""

from __future__ import annotations

from typing import Any, ClassVar

import py_trees
from py_trees.common import Status

from ..geometry import Pose2D
from ..robot import FailureReason, NavigationHandle, NavStatus


class NavigationAction(py_trees.behaviour.Behaviour):
    """Drive to ``goal()``; the hooks turn the outcome into the node's status.

    A hook returning RUNNING means "not finished": the next ``goal()`` is sent at once, up to
    ``goals_per_tick()`` goals in one tick (a follower may pass several waypoints in one tick).
    """

    activity: ClassVar[str | None] = None      # what ctx.state shows while the node runs (None: left as is)

    def __init__(self, name: str, ctx: Any):
        super().__init__(name)
        self.ctx = ctx
        self.handle: NavigationHandle | None = None

    # --- hooks -----------------------------------------------------------------------------------
    def goal(self) -> Pose2D | None:
        """Where to drive now; None when there is nothing to drive to (see ``on_no_goal``)."""
        raise NotImplementedError

    def on_no_goal(self) -> Status:
        return Status.FAILURE

    def on_success(self) -> Status:
        return Status.SUCCESS

    def on_failure(self, reason: FailureReason | None) -> Status:
        return Status.FAILURE

    def on_cancelled(self) -> Status:
        """The goal was cancelled from outside this node (a Stop, the plugin), not by halting it."""
        return Status.FAILURE

    def on_halted(self) -> None:
        """The node was halted while it had a goal out (already cancelled if it was still running)."""

    def goals_per_tick(self) -> int:
        return 1

    # --- py_trees --------------------------------------------------------------------------------
    def initialise(self) -> None:
        self.handle = None

    def update(self) -> Status:
        if self.activity is not None:
            self.ctx.state = self.activity
        for _ in range(self.goals_per_tick()):
            if self.handle is None:
                goal = self.goal()
                if goal is None:
                    return self.on_no_goal()
                self.handle = self.ctx.robot.navigate(goal)
            status = self.handle.status
            if status is NavStatus.RUNNING:
                return Status.RUNNING
            reason, self.handle = self.handle.reason, None
            if status is NavStatus.SUCCEEDED:
                result = self.on_success()
            elif status is NavStatus.CANCELLED:
                result = self.on_cancelled()
            else:
                result = self.on_failure(reason)
            if result != Status.RUNNING:
                return result
        return Status.RUNNING

    def terminate(self, new_status: Status) -> None:
        pending = self.handle is not None
        if pending and new_status == Status.INVALID and self.handle.status is NavStatus.RUNNING:
            self.handle.cancel()                # preempted / halted: stop pursuing this goal
        self.handle = None
        if pending and new_status == Status.INVALID:
            self.on_halted()

    # --- for subclasses --------------------------------------------------------------------------
    def cancel_goal(self) -> None:
        """Drop the goal out (cancelling it; on a finished goal that only makes sure the base stops)."""
        if self.handle is not None:
            self.handle.cancel()
            self.handle = None
