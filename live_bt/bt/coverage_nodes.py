"""Coverage following and inspection preemption: the nodes that drive the global path and the LIVE detours.

FollowCoverage drives the waypoint manager's global path waypoint by waypoint through the robot's
navigation handle. Preempt ticks an interrupting branch first (RegionAvailable -> InspectRegion in
the shipped tree): while it runs, the main branch is halted (its handle cancelled); when it ends,
the main branch resumes where the waypoint manager left off. Halting any of these nodes cancels
its running navigation handle.
"""

from __future__ import annotations

import py_trees
from py_trees.common import Status

from ..mission.fields import Param
from ..robot import FailureReason, NavStatus
from .registry import register


class _Navigating(py_trees.behaviour.Behaviour):
    """Base of nodes that own one navigation handle: it is cancelled whenever the node is halted."""

    def __init__(self, name: str, ctx):
        super().__init__(name)
        self.ctx = ctx
        self.handle = None

    def _drive(self, goal):
        self.handle = self.ctx.robot.navigate(goal)
        return self.handle

    def terminate(self, new_status: Status) -> None:
        if self.handle is not None and new_status == Status.INVALID and self.handle.status is NavStatus.RUNNING:
            self.handle.cancel()            # preempted / halted: stop pursuing this goal
        self.handle = None


class FollowCoverage(_Navigating):
    """Drive the global plan: next waypoint on success, SUCCESS at the end, FAILURE when navigation fails.

    A new plan version from the server (replan) restarts the path. With ``skip_unreachable`` a
    waypoint the navigator reports unreachable is passed over instead of failing the branch; with
    ``skip_after_failures`` = N > 0, so is one whose navigation has failed N times (the recoveries in
    between did not help), as long as the robot itself is healthy.
    """

    def __init__(self, name: str, ctx, skip_unreachable: bool = True, skip_after_failures: int = 0):
        super().__init__(name, ctx)
        self.skip_unreachable = skip_unreachable
        self.skip_after_failures = skip_after_failures
        self.unreachable_skipped = 0
        self.failed_skipped = 0
        self._failures: dict[tuple[int | None, int], int] = {}   # (plan version, waypoint index) -> failures

    def _sync_plan(self) -> bool:
        """Load the server's plan into the waypoint manager when it changed; True if it did."""
        wpm, server = self.ctx.waypoints, self.ctx.server
        version = server.plan_version(self.ctx.name)
        if wpm.plan_version == version and wpm.waypoints:
            return False
        plan = server.plan_for(self.ctx.name)
        wpm.set_path(list(plan.waypoints) if plan is not None else [], version)
        return True

    def initialise(self) -> None:
        self._sync_plan()
        self.handle = None

    def update(self) -> Status:
        ctx = self.ctx
        ctx.current_node, ctx.state = self.name, "covering"
        if self._sync_plan() and self.handle is not None:
            self.handle.cancel()
            self.handle = None
        wpm = ctx.waypoints
        for _ in range(len(wpm.waypoints) + 1):       # bounded: at most one pass over the path per tick
            if wpm.current_global() is None:
                return Status.SUCCESS
            if self.handle is None:
                self._drive(wpm.current_global())
            status = self.handle.status
            if status is NavStatus.RUNNING:
                return Status.RUNNING
            reason = self.handle.reason
            self.handle = None
            if status is NavStatus.SUCCEEDED:
                ctx.progress += 1
                if wpm.reached() is None:
                    return Status.SUCCESS
                continue
            if status is NavStatus.FAILED and self._skip(reason):
                if wpm.reached() is None:
                    return Status.SUCCESS
                continue
            ctx.last_failure = reason or FailureReason.CANCELLED
            self.feedback_message = f"navigation failed: {ctx.last_failure}"
            return Status.FAILURE
        return Status.RUNNING


    def _skip(self, reason: FailureReason | None) -> bool:
        """Whether the failed waypoint is passed over (and noted) instead of failing the branch."""
        ctx, wpm = self.ctx, self.ctx.waypoints
        if not ctx.robot.healthy():
            return False                      # a bumped / fallen robot is out: never hide that
        if reason is FailureReason.UNREACHABLE and self.skip_unreachable:
            self.unreachable_skipped += 1
            ctx.event(f"skipped unreachable waypoint {wpm.index}")
            return True
        key = (wpm.plan_version, wpm.index)
        self._failures[key] = self._failures.get(key, 0) + 1
        if self.skip_after_failures and self._failures[key] >= self.skip_after_failures:
            self.failed_skipped += 1
            ctx.event(f"skipped waypoint {wpm.index} after {self._failures[key]} failures ({reason})")
            return True
        return False


@register("FollowCoverage", "action", "Drive the robot's global coverage plan waypoint by waypoint (the waypoint "
          "manager keeps the position, so a preempted follow resumes where it left off). SUCCESS at the end of the "
          "path, FAILURE when navigation fails; a replan from the server restarts it on the new path.",
          {"skip_unreachable": Param("bool", True, "pass over a waypoint the navigator reports unreachable"),
           "skip_after_failures": Param("int", 0, "pass over a waypoint whose navigation failed this many times "
                                                  "(0: never; the robot must still be healthy)", minimum=0)})
def _follow(name, params, children, ctx):
    return FollowCoverage(name, ctx, params["skip_unreachable"], params["skip_after_failures"])


class InspectRegion(_Navigating):
    """Drive to the waypoint manager's active priority waypoint; release the region when done."""

    def initialise(self) -> None:
        self.handle = None
        self.region = None

    def update(self) -> Status:
        ctx = self.ctx
        ctx.current_node, ctx.state = self.name, "inspecting"
        wpm = ctx.waypoints
        if self.handle is None:
            if not wpm.has_priority:
                return Status.FAILURE
            self.region = wpm.priority.region_id
            self._drive(wpm.priority.pose)
        status = self.handle.status
        if status is NavStatus.RUNNING:
            return Status.RUNNING
        self.handle = None
        self._finish(status is NavStatus.SUCCEEDED)
        if status is NavStatus.SUCCEEDED:
            ctx.progress += 1
            return Status.SUCCESS
        return Status.FAILURE

    def _finish(self, inspected: bool) -> None:
        wpm = self.ctx.waypoints
        if wpm.has_priority:
            wpm.priority_done()
        if self.region is not None:
            self.ctx.server.release_region(self.ctx.name, self.region, inspected)
            self.ctx.event(f"region {self.region} {'inspected' if inspected else 'abandoned'}")
        self.region = None

    def terminate(self, new_status: Status) -> None:
        running = self.handle is not None
        super().terminate(new_status)
        if new_status == Status.INVALID and running:
            self._finish(False)               # halted mid-visit: give the region back to the team


@register("InspectRegion", "action", "Drive to the active priority waypoint (a view of an inspection region) and "
          "release the region to the server: SUCCESS when reached, FAILURE when unreachable or none is active.")
def _inspect(name, params, children, ctx):
    return InspectRegion(name, ctx)


class Preempt(py_trees.composites.Composite):
    """Children [interrupt, main]. The interrupt branch is ticked first every tick; while it runs, main is halted.

    Whatever the interrupt branch returns, the Preempt node only finishes with the main branch's
    result: an ended interruption resumes main in the same tick.
    """

    def __init__(self, name: str, children):
        super().__init__(name, children)
        if len(self.children) != 2:
            raise ValueError("Preempt takes exactly two children: [interrupt, main]")

    def tick(self):
        if self.status != Status.RUNNING:
            self.initialise()
        interrupt, main = self.children
        yield from interrupt.tick()
        if interrupt.status == Status.RUNNING:
            if main.status == Status.RUNNING:
                main.stop(Status.INVALID)       # cancels main's navigation handle
            self.current_child = interrupt
            self.status = Status.RUNNING
            yield self
            return
        self.current_child = main
        yield from main.tick()
        if main.status == Status.RUNNING:
            self.status = Status.RUNNING
        else:
            self.stop(main.status)
        yield self


@register("Preempt", "composite", "Inspection preemption: children [interrupt, main]. The interrupt branch "
          "(e.g. RegionAvailable then InspectRegion) is ticked first; while it runs the main branch (FollowCoverage) "
          "is halted and its navigation cancelled; afterwards main resumes. Finishes with main's result.", children=2)
def _preempt(name, params, children, ctx):
    return Preempt(name, children)
