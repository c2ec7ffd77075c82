"""Coverage following and inspection preemption: the nodes that drive the global path and the LIVE detours.

FollowCoverage drives the waypoint manager's global path waypoint by waypoint. Preempt ticks an
interrupting branch first (RegionAvailable -> InspectRegion in the shipped tree): while it runs, the
main branch is halted (its navigation cancelled); when it ends, the main branch resumes where the
waypoint manager left off.
"""

from __future__ import annotations

from typing import Any

import py_trees
from py_trees.common import Status

from ..executive.waypoint_manager import SkipPolicy, SkipReason
from ..fields import Param
from ..geometry import Pose2D
from ..robot import FailureReason
from .nav_action import NavigationAction
from .node_spec import register


@register("FollowCoverage", "action")
class FollowCoverage(NavigationAction):
    """Drive the robot's global coverage plan waypoint by waypoint (the waypoint manager keeps the position, so a
    preempted follow resumes where it left off). SUCCESS at the end of the path, FAILURE when navigation fails;
    a replan from the server restarts it on the new path.

    Whether a failed waypoint is passed over instead is the waypoint manager's call under this node's
    SkipPolicy, asked only while the robot itself is healthy.
    """

    PARAMS = {"skip_unreachable": Param("bool", True, "pass over a waypoint the navigator reports unreachable"),
              "skip_after_failures": Param("int", 0, "pass over a waypoint whose navigation failed this many times "
                                                     "(0: never; the robot must still be healthy)", minimum=0)}
    activity = "covering"

    def __init__(self, name: str, ctx: Any, skip_unreachable: bool = True, skip_after_failures: int = 0):
        super().__init__(name, ctx)
        self.policy = SkipPolicy(skip_unreachable, skip_after_failures)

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
        super().initialise()
        self._sync_plan()

    def update(self) -> Status:
        if self._sync_plan():
            self.cancel_goal()                  # a replan: drive the new path from its start
        return super().update()

    def goals_per_tick(self) -> int:
        return len(self.ctx.waypoints.waypoints) + 1    # bounded: at most one pass over the path per tick

    def goal(self) -> Pose2D | None:
        return self.ctx.waypoints.current_global()

    def on_no_goal(self) -> Status:
        return Status.SUCCESS

    def on_success(self) -> Status:
        self.ctx.progress += 1
        self.ctx.waypoints.reached()
        return self._next()

    def on_failure(self, reason: FailureReason | None) -> Status:
        ctx = self.ctx
        if not ctx.robot.healthy():             # a bumped / fallen robot is out: never hide that
            return self._fail(reason)
        skip = ctx.waypoints.navigation_failed(reason, self.policy)
        if skip is None:
            return self._fail(reason)
        if skip.why is SkipReason.UNREACHABLE:
            ctx.event(f"skipped unreachable waypoint {skip.index}")
        else:
            ctx.event(f"skipped waypoint {skip.index} after {skip.failures} failures ({reason})")
        return self._next()

    def on_cancelled(self) -> Status:
        return self._fail(FailureReason.CANCELLED)

    def _next(self) -> Status:
        """RUNNING on to the next waypoint (sent in this tick), SUCCESS past the last."""
        return Status.SUCCESS if self.ctx.waypoints.current_global() is None else Status.RUNNING

    def _fail(self, reason: FailureReason | None) -> Status:
        self.ctx.last_failure = reason or FailureReason.CANCELLED
        self.feedback_message = f"navigation failed: {self.ctx.last_failure}"
        return Status.FAILURE


@register("InspectRegion", "action")
class InspectRegion(NavigationAction):
    """Drive to the active priority waypoint (a view of an inspection region), hold still there ``look``
    seconds facing the region (a detector needs steady frames; the robot arrives turning), and release the
    region to the server: SUCCESS when done, FAILURE when unreachable, none is active, or the visit took
    longer than ``timeout`` (a failed attempt for the team's registry).

    Halted mid-visit or mid-look (a yield, a branch of higher priority), it gives the region back to the team
    as not inspected and as halted: no failed attempt, so it is offered again.
    """

    activity = "inspecting"
    PARAMS = {"look": Param("float", 0.0, "seconds held still at the viewpoint before the region counts as "
                                          "inspected", minimum=0.0),
              "timeout": Param("float", 0.0, "seconds of mission time one visit (drive and look) may take before "
                                             "it fails, a failed attempt on its claim; 0: no limit", minimum=0.0)}

    def __init__(self, name: str, ctx: Any, look: float = 0.0, timeout: float = 0.0):
        super().__init__(name, ctx)
        self.look = float(look)
        self.timeout = float(timeout)
        self.region = None
        self.look_until: float | None = None
        self.deadline: float | None = None

    def initialise(self) -> None:
        super().initialise()
        self.region = None
        self.look_until = None
        self.deadline = None

    def update(self) -> Status:
        now = self.ctx.clock.now()
        if self.deadline is not None and now + 1e-9 >= self.deadline:
            self.cancel_goal()
            self.look_until = self.deadline = None
            return self.on_failure(FailureReason.TIMEOUT)
        status = self._visit()
        if self.region is None:
            self.deadline = None
        elif self.deadline is None and self.timeout > 0:
            self.deadline = now + self.timeout        # the visit to this claim started in this tick
        return status

    def _visit(self) -> Status:
        if self.look_until is None:
            return super().update()
        self.ctx.state = self.activity
        if self.ctx.clock.now() + 1e-9 < self.look_until and not self.seen_enough():
            return Status.RUNNING
        self.look_until = None
        return self._inspected()

    def goal(self) -> Pose2D | None:
        wpm = self.ctx.waypoints
        if not wpm.has_priority:
            return None
        self.region = wpm.priority.region_id    # the region this visit releases, however it ends
        return wpm.priority.pose

    def on_success(self) -> Status:
        if self.hold() > 0:
            self.look_until = self.ctx.clock.now() + self.hold()
            return Status.RUNNING
        return self._inspected()

    def hold(self) -> float:
        """Seconds to hold still at the viewpoint (at most: ``seen_enough`` may end the look sooner)."""
        return self.look

    def seen_enough(self) -> bool:
        """Whether the look can end before its time: never for a region (its frames go to LIVE's filter)."""
        return False

    def on_failure(self, reason: FailureReason | None) -> Status:
        self._finish(False)
        return Status.FAILURE

    def on_cancelled(self) -> Status:
        return self.on_failure(FailureReason.CANCELLED)

    def on_halted(self) -> None:
        self._finish(False, halted=True)

    def terminate(self, new_status: Status) -> None:
        looking, self.look_until = self.look_until is not None, None
        super().terminate(new_status)
        if looking and new_status == Status.INVALID:
            self._finish(False, halted=True)
        self.deadline = None

    def _inspected(self) -> Status:
        self._finish(True)
        self.ctx.progress += 1
        return Status.SUCCESS

    def _finish(self, inspected: bool, halted: bool = False) -> None:
        wpm = self.ctx.waypoints
        if wpm.has_priority:
            wpm.priority_done()
        if self.region is not None:
            self.ctx.server.release_region(self.ctx.name, self.region, inspected, halted=halted)
            self.ctx.event(f"region {self.region} {visit_outcome(inspected, halted, 'inspected')}")
        self.region = None


@register("Preempt", "composite", children=2)
class Preempt(py_trees.composites.Composite):
    """Inspection preemption: children [interrupt, main]. The interrupt branch (e.g. RegionAvailable then
    InspectRegion) is ticked first; while it runs the main branch (FollowCoverage) is halted and its navigation
    cancelled; afterwards main resumes. Finishes with main's result.

    Whatever the interrupt branch returns, an ended interruption resumes main in the same tick.
    """

    def __init__(self, name: str, ctx: Any, children: list[py_trees.behaviour.Behaviour]):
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


def visit_outcome(done: bool, halted: bool, word: str) -> str:
    """How a claimed visit ended, for the event log."""
    return word if done else ("handed back (halted)" if halted else "abandoned")
