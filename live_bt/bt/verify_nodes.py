"""Second looks at what the team is unsure of: unconfirmed object tracks, and after coverage every open claim.

VerifyTrack sends the robot to view an unconfirmed track from a viewpoint the server picks (team.viewpoints,
as for a region) and claims for it; the robot holds still there until the tracks' sequential test decides the
track (confirmed or deleted), at most ``track_look`` seconds, as a test at a far viewpoint's low detection
rate needs more frames than one near. InspectRemaining is for a robot whose coverage is done while objects
are missing: it takes open inspection regions, then unconfirmed tracks, team-wide, one after the other,
until the server has none left for it. Both are InspectRegion's visit (drive, hold still, hand back);
halted, they give their claim back uninspected.
"""

from __future__ import annotations

from typing import Any

from py_trees.common import Status

from ..fields import Param
from ..geometry import Pose2D
from ..team.port import PriorityWaypoint
from .coverage_nodes import InspectRegion
from .node_spec import register

REGION = "region"
TRACK = "track"


@register("VerifyTrack", "action")
class VerifyTrack(InspectRegion):
    """Look again at an unconfirmed object track: the server offers one (claimed for this robot, with a pose
    to view it from), the robot drives there and holds still until the server's test decides the track, at
    most ``track_look`` seconds: SUCCESS when done, FAILURE when there is none to verify or it is unreachable.
    Halted, it hands the track back unverified."""

    activity = "verifying"
    kinds: tuple[str, ...] = (TRACK,)
    PARAMS = {**InspectRegion.PARAMS,
              "track_look": Param("float", 0.0, "seconds at most held still at a track's viewpoint; the look "
                                                 "ends once the server's test has confirmed or deleted the track",
                                  minimum=0.0)}

    def __init__(self, name: str, ctx: Any, look: float = 0.0, track_look: float = 0.0):
        super().__init__(name, ctx, look)
        self.track_look = float(track_look)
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

    def hold(self) -> float:
        return self.track_look if self.kind == TRACK else self.look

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

    def _finish(self, inspected: bool) -> None:
        if self.region is not None:
            if self.kind == REGION:
                self.ctx.server.release_region(self.ctx.name, self.region, inspected)
            else:
                self.ctx.server.release_track(self.ctx.name, self.region, inspected)
            self.ctx.event(f"{self.kind} {self.region} {'looked at' if inspected else 'abandoned'}")
        self.region = None
        self.offer = None


@register("InspectRemaining", "action")
class InspectRemaining(VerifyTrack):
    """After coverage, while objects are missing: visit the open inspection regions, then the unconfirmed
    tracks, team-wide and claimed through the server, one after the other; SUCCESS when the server offers
    none (or the mission's objects are confirmed), FAILURE when a visit's navigation fails."""

    activity = "inspecting remaining"
    kinds = (REGION, TRACK)

    def update(self) -> Status:
        if self.ctx.server.done():
            return Status.SUCCESS
        return super().update()

    def on_no_goal(self) -> Status:
        return Status.SUCCESS

    def _inspected(self) -> Status:
        super()._inspected()
        return Status.RUNNING      # on to the next claim, sent in this tick
