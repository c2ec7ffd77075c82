"""The team a coverage planner plans for (RobotSpec) and what it returns (RobotPlan, TeamPlan)."""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np

from ..errors import InputError
from ..geometry import Pose2D
from ..robot import CameraModel, LidarModel, RobotModel


@dataclass
class RobotSpec:
    """One robot as the planner sees it: start pose, cruise speed (m/s), footprint radius (m), sensors."""

    name: str
    start: Pose2D
    speed: float
    footprint_radius: float = 0.25
    lidar: LidarModel = field(default_factory=LidarModel)
    camera: CameraModel = field(default_factory=CameraModel)

    @classmethod
    def from_model(cls, name: str, start: Pose2D, model: RobotModel) -> RobotSpec:
        """Build from a mission RobotModel (speed = its max linear speed)."""
        return cls(name, start, model.max_linear_speed, model.footprint_radius, model.lidar, model.camera)

    def lidar_radius(self) -> float:
        """Radius of the disc inscribed in the lidar costmap rectangle at any heading (also <= range_max)."""
        return min(self.lidar.costmap_half_width, self.lidar.costmap_forward, self.lidar.range_max)

    def with_start(self, start: Pose2D) -> RobotSpec:
        return RobotSpec(self.name, start, self.speed, self.footprint_radius, self.lidar, self.camera)


@dataclass
class RobotPlan:
    """One robot's plan: ordered waypoints (poses; heading = camera direction or direction of travel),
    the concatenated collision-free path (K, 2) from the start through every waypoint, its length (m)."""

    waypoints: list[Pose2D]
    path: np.ndarray
    length: float
    speed: float = 1.0

    @property
    def duration(self) -> float:
        """Time to drive the path at the robot's speed (s)."""
        return self.length / self.speed


def makespan_of(plans) -> float:
    """The time the slowest robot of ``plans`` (name -> RobotPlan) takes to drive its plan (s)."""
    return max((p.duration for p in plans.values()), default=0.0)


@dataclass
class TeamPlan:
    """Plans for the whole team plus what they achieve.

    ``makespan`` is max_i(length_i / speed_i) in seconds, ``total_length`` the sum of lengths (m),
    ``coverage`` the fraction of the reachable, not yet observed free cells that the setting's sensor
    footprint (lidar rectangle or camera triangle, line of sight on the map) covers as the robots follow
    the plan (at each waypoint's heading, and facing the direction of travel along the path);
    ``waypoint_coverage`` the same at the waypoints alone; for an oracle plan both are the fraction of
    targets viewed. ``unreachable`` holds (M, 2) world points the plan could not cover:
    free cells that no robot can reach (or, for the oracle, targets no camera can view from reachable
    space). ``notes`` say in words what could not be done.
    """

    plans: dict[str, RobotPlan]
    makespan: float
    total_length: float
    coverage: float
    unreachable: np.ndarray = field(default_factory=lambda: np.zeros((0, 2)))
    setting: str = ""
    uncovered: np.ndarray = field(default_factory=lambda: np.zeros((0, 2)))
    resolution: float = 0.0
    plan_time: float = 0.0
    notes: list[str] = field(default_factory=list)
    waypoint_coverage: float = 0.0

    @property
    def waypoint_count(self) -> int:
        return sum(len(p.waypoints) for p in self.plans.values())


def validate_team(team: Sequence[RobotSpec]) -> list[RobotSpec]:
    """Check names, speeds, radii and sensor sizes; raise InputError naming the robot and the key."""
    team = list(team or [])
    if not team:
        raise InputError("the team is empty: give at least one RobotSpec", "team")
    seen: set[str] = set()
    for r in team:
        where = f"team[{r.name!r}]"
        if not isinstance(r, RobotSpec):
            raise InputError(f"expected a RobotSpec, got {type(r).__name__}", "team")
        if r.name in seen:
            raise InputError(f"robot name {r.name!r} appears twice", where, "name")
        seen.add(r.name)
        if not (isinstance(r.speed, int | float) and math.isfinite(r.speed) and r.speed > 0):
            raise InputError(f"speed must be a positive number of m/s, got {r.speed!r}", where, "speed")
        if not (math.isfinite(r.footprint_radius) and r.footprint_radius >= 0):
            raise InputError(f"footprint_radius must be >= 0, got {r.footprint_radius!r}", where, "footprint_radius")
        if not all(math.isfinite(v) for v in (r.start.x, r.start.y, r.start.yaw)):
            raise InputError(f"start pose is not finite: {r.start}", where, "start")
        if not r.lidar_radius() > 0:
            raise InputError("lidar costmap rectangle has no area", where, "lidar")
        if not (0 < r.camera.hfov < 2 * math.pi and r.camera.max_range > 0):
            raise InputError(f"camera needs 0 < hfov < 2 pi and max_range > 0, got {r.camera}", where, "camera")
    return team
