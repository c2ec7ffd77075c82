"""The one interface a robot uses to reach the search server, and the values that cross it.

Behavior-tree nodes, RobotRuntime and the waypoint manager call only ``ServerPort``, so a robot runs the
same against the in-process SearchServer and against RemoteServer (the ROS 2 robot side).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Protocol, runtime_checkable

import numpy as np
from numpy.typing import NDArray

from ..detection import Detection
from ..fov import FoV
from ..geometry import Pose2D
from ..robot import FailureReason, PoseEstimate


@dataclass(frozen=True)
class PriorityWaypoint:
    """A pose from which the camera sees team inspection region ``region_id`` (what ``offer_region`` hands out)."""

    region_id: str
    pose: Pose2D


class GlobalPlan(Protocol):
    """A robot's coverage plan as the port hands it out: the waypoints the waypoint manager follows."""

    @property
    def waypoints(self) -> list[Pose2D]: ...


class RegionSighting(Protocol):
    """An inspection region as a robot's tracker reports it: the fields the team registry merges."""

    @property
    def id(self) -> str: ...
    @property
    def x(self) -> float: ...
    @property
    def y(self) -> float: ...
    @property
    def support(self) -> int: ...
    @property
    def first_seen(self) -> float: ...
    @property
    def last_seen(self) -> float: ...
    @property
    def state(self) -> str: ...


@runtime_checkable
class ServerPort(Protocol):
    """What a robot calls on the search server; ``robot`` is always the caller's own name."""

    # -- plans
    def plan_for(self, robot: str) -> GlobalPlan | None:
        """The robot's current coverage plan (None until one has arrived)."""
        ...

    def plan_version(self, robot: str) -> int:
        """Bumps whenever the robot's plan changes, so coverage restarts on the new one."""
        ...

    def request_replan(self, robots: list[str] | None = None) -> None:
        """Ask for new plans for ``robots`` (None: every healthy robot) over what is not yet observed."""
        ...

    # -- observations
    def observe(self, robot: str, estimate: PoseEstimate | None, fovs: Sequence[FoV],
                regions: Sequence[RegionSighting], detections: Sequence[Detection]) -> None:
        """One localization step: pose (the heartbeat), sensor FoVs, tracker regions, detections."""
        ...

    def camera_seen(self, xy: NDArray[np.float64]) -> NDArray[np.bool_]:
        """Whether each (N, 2) point lies in a cell some camera has seen."""
        ...

    def waypoint_observed(self, pose: Pose2D, radius: float, fraction: float) -> bool:
        """Whether ``fraction`` of the free cells within ``radius`` of ``pose`` are seen by the planned sensor."""
        ...

    def teammate_poses(self, robot: str) -> dict[str, Pose2D]:
        """The latest known pose of every other robot of the team."""
        ...

    # -- inspection regions
    def offer_region(self, robot: str, pose: Pose2D) -> PriorityWaypoint | None:
        """A region to inspect, claimed for ``robot``, with the pose to view it from; None when there is none."""
        ...

    def release_region(self, robot: str, region_id: str, inspected: bool, halted: bool = False) -> None:
        """Hand a claimed region back, inspected or not; ``halted``: the robot's tree halted the visit (a yield,
        a branch of higher priority), which is no failed attempt."""
        ...

    # -- object tracks
    def offer_track(self, robot: str, pose: Pose2D) -> PriorityWaypoint | None:
        """An unconfirmed object track to look at again, claimed for ``robot`` (``region_id``: the track id), with
        the pose to view it from; None when there is none."""
        ...

    def release_track(self, robot: str, track_id: str, inspected: bool, halted: bool = False) -> None:
        """Hand a claimed track back, looked at or not; ``halted`` as for a region."""
        ...

    def track_decided(self, track_id: str) -> bool:
        """Whether the tracks' test has decided track ``track_id`` (confirmed or deleted it): a look can end."""
        ...

    # -- mission
    def report_failure(self, robot: str, reason: FailureReason) -> None:
        """The robot is out of the mission for good."""
        ...

    def done(self) -> bool:
        """The mission's count of objects of its class is confirmed."""
        ...
