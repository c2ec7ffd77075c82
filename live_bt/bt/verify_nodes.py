"""Second looks at what the team is unsure of: unconfirmed object tracks, and after coverage every open claim.

VerifyTrack sends the robot to view an unconfirmed track from a viewpoint the server picks (team.viewpoints,
as for a region) and claims for it; the robot holds still there until the tracks' sequential test decides the
track (confirmed or deleted), at most ``look`` seconds, as a test at a far viewpoint's low detection
rate needs more frames than one near. InspectRemaining is for a robot whose coverage is done while objects
are missing: it takes open inspection regions, then unconfirmed tracks, team-wide, one after the other;
with none on offer it waits for more while a teammate is still on the move (a searching teammate opens
new regions and tracks, and a track is offered only ``verify_after`` s after it was last seen). Both are
InspectRegion's visit (drive, hold still, hand back); halted, they give their claim back uninspected.
"""

from __future__ import annotations

import math
from typing import Any

from py_trees.common import Status

from ..fields import Param
from ..geometry import Pose2D, wrap_angle
from ..team.port import PriorityWaypoint
from .coverage_nodes import InspectRegion, visit_outcome
from .node_spec import register

REGION = "region"
TRACK = "track"
MOVED, TURNED = 0.1, 0.1    # m, rad a teammate's pose estimate must change by to count as on the move (the
                            # estimate of a standing robot still creeps as its drift correction settles)


@register("VerifyTrack", "action")
class VerifyTrack(InspectRegion):
    """Look again at an unconfirmed object track: the server offers one (claimed for this robot, with a pose
    to view it from), the robot drives there and holds still until the server's test decides the track, at
    most ``look`` seconds: SUCCESS when done, FAILURE when there is none to verify or it is unreachable.
    Halted, it hands the track back unverified."""

    activity = "verifying"
    kinds: tuple[str, ...] = (TRACK,)
    PARAMS = {"look": Param("float", 0.0, "seconds at most held still at the track's viewpoint; the look ends "
                                          "once the server's test has confirmed or deleted the track", minimum=0.0),
              "timeout": InspectRegion.PARAMS["timeout"]}

    def __init__(self, name: str, ctx: Any, look: float = 0.0, timeout: float = 0.0):
        super().__init__(name, ctx, look, timeout)
        self.offer: PriorityWaypoint | None = None
        self.kind = TRACK

    def initialise(self) -> None:
        super().initialise()
        self.offer = None

    def goal(self) -> Pose2D | None:
        if self.offer is None:
            self.offer = self._next_offer()
            if self.offer is None:
                return None
        self.region = self.offer.region_id     # the claim this visit releases, however it ends
        return self.offer.pose

    def seen_enough(self) -> bool:
        """A track's look ends once the server's test has decided it."""
        return self.kind == TRACK and self.region is not None and self.ctx.server.track_decided(self.region)

    def _next_offer(self) -> PriorityWaypoint | None:
        est = self.ctx.robot.pose()
        if est is None:
            return None
        server, name = self.ctx.server, self.ctx.name
        for kind in self.kinds:
            offer = server.offer_region(name, est.pose) if kind == REGION else server.offer_track(name, est.pose)
            if offer is not None:
                self.kind = kind
                return offer
        return None

    def _finish(self, inspected: bool, halted: bool = False) -> None:
        if self.region is not None:
            if self.kind == REGION:
                self.ctx.server.release_region(self.ctx.name, self.region, inspected, halted=halted)
            else:
                self.ctx.server.release_track(self.ctx.name, self.region, inspected, halted=halted)
            self.ctx.event(f"{self.kind} {self.region} {visit_outcome(inspected, halted, 'looked at')}")
        self.region = None
        self.offer = None


@register("InspectRemaining", "action")
class InspectRemaining(VerifyTrack):
    """After coverage, while objects are missing: visit the open inspection regions, then the unconfirmed
    tracks, team-wide and claimed through the server, one after the other. With none on offer it holds still
    and asks again every tick until no teammate has moved for ``settle`` s (nor has it waited that long):
    SUCCESS then, or when the server hands the robot a new plan while it waits (reallocation: the tree covers
    it next), or once the mission's objects are confirmed; FAILURE when a visit's navigation fails. A region
    is looked at ``look`` s, a track until the server's test decides it, at most ``track_look`` s."""

    PARAMS = {**InspectRegion.PARAMS,
              "track_look": Param("float", 0.0, "seconds at most held still at a track's viewpoint; the look "
                                                 "ends once the server's test has confirmed or deleted the track",
                                  minimum=0.0),
              "settle": Param("float", 10.0, "s without a teammate on the move (and of waiting) before a robot "
                                             "with nothing on offer ends", minimum=0.0)}
    activity = "inspecting remaining"
    kinds = (REGION, TRACK)

    def __init__(self, name: str, ctx: Any, look: float = 0.0, track_look: float = 0.0, settle: float = 10.0,
                 timeout: float = 0.0):
        super().__init__(name, ctx, look, timeout)
        self.track_look = float(track_look)
        self.settle = float(settle)
        self.waiting_since: float | None = None
        self.mates: dict[str, tuple[Pose2D, float]] = {}   # teammate -> (pose when last on the move, when)
        self.plan_version: int | None = None

    def initialise(self) -> None:
        super().initialise()
        self.waiting_since = None
        self.mates = {}
        self.plan_version = self.ctx.server.plan_version(self.ctx.name)

    def update(self) -> Status:
        if self.ctx.server.done():
            return Status.SUCCESS
        return super().update()

    def hold(self) -> float:
        return self.track_look if self.kind == TRACK else self.look

    def goal(self) -> Pose2D | None:
        pose = super().goal()
        if pose is not None:
            self.waiting_since = None
        return pose

    def on_no_goal(self) -> Status:
        if self.ctx.server.plan_version(self.ctx.name) != self.plan_version:
            return Status.SUCCESS           # reallocated work: coverage again
        now = self.ctx.clock.now()
        if self.waiting_since is None:
            self.waiting_since = now
        moving = self._team_moved(now)
        if now - self.waiting_since + 1e-9 >= self.settle and not moving:
            return Status.SUCCESS
        self.ctx.state = "waiting for work"
        return Status.RUNNING

    def _team_moved(self, now: float) -> bool:
        """Whether a teammate's pose changed by MOVED / TURNED within the last ``settle`` s (first seen: now)."""
        for mate, pose in self.ctx.server.teammate_poses(self.ctx.name).items():
            last = self.mates.get(mate)
            if last is None or (math.hypot(pose.x - last[0].x, pose.y - last[0].y) > MOVED
                                or abs(wrap_angle(pose.yaw - last[0].yaw)) > TURNED):
                self.mates[mate] = (pose, now)
        return any(now - t + 1e-9 < self.settle for _pose, t in self.mates.values())

    def _inspected(self) -> Status:
        super()._inspected()
        return Status.RUNNING      # on to the next claim, sent in this tick
