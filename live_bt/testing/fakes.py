"""Small fakes for tests and benchmarks of the executive: a scriptable robot plugin and a search-server stand-in.

FakeRobot implements live_bt.robot.RobotPlugin: it drives straight at ``speed`` toward its goal on
every SimClock advance, and ``fail_next`` makes the next navigations fail with given reasons.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

from live_bt.clock import SimClock
from live_bt.geometry import Pose2D
from live_bt.robot import FailureReason, GoalHandle, NavStatus, PoseEstimate, RobotModel, RobotPlugin

ORIGIN = Pose2D(0.0, 0.0, 0.0)


class FakeHandle(GoalHandle):
    """A GoalHandle the test (or FakeRobot's motion) ends with ``succeed()`` / ``fail(reason)``."""

    @property
    def cancelled(self) -> bool:
        return self.status is NavStatus.CANCELLED

    def succeed(self) -> None:
        self.finish(NavStatus.SUCCEEDED)

    def fail(self, reason: FailureReason) -> None:
        self.finish(NavStatus.FAILED, reason)


class FakeRobot(RobotPlugin):
    """Drives in a straight line; ``auto=False`` leaves every handle running until the test ends it."""

    def __init__(self, name: str, clock: SimClock, start: Pose2D = ORIGIN, speed: float = 1.0,
                 auto: bool = True, model: RobotModel | None = None):
        self.name, self.clock, self.model = name, clock, model or RobotModel()
        self.true_pose = start
        self.speed, self.auto = speed, auto
        self.handles: list[FakeHandle] = []
        self.fail_next: list[FailureReason] = []
        self.stops = 0
        self.dead: FailureReason | None = None
        self.pending_detections: list = []
        clock.on_advance(self._step)

    @property
    def goals(self) -> list[Pose2D]:
        return [h.goal for h in self.handles]

    @property
    def current(self) -> FakeHandle | None:
        return self.handles[-1] if self.handles else None

    def _step(self, t: float, dt: float) -> None:
        h = self.current
        if h is None or h.status is not NavStatus.RUNNING or not self.auto or self.dead:
            return
        if getattr(h, "doomed", None):
            h.fail(h.doomed)
            return
        dx, dy = h.goal.x - self.true_pose.x, h.goal.y - self.true_pose.y
        d = math.hypot(dx, dy)
        step = self.speed * dt
        if d <= step + 1e-9:
            self.true_pose = h.goal
            h.succeed()
        else:
            self.true_pose = Pose2D(self.true_pose.x + dx / d * step, self.true_pose.y + dy / d * step,
                                    math.atan2(dy, dx))

    # RobotPlugin
    def pose(self) -> PoseEstimate:
        return PoseEstimate(self.true_pose, self.clock.now())

    def scan(self):
        return None

    def detections(self) -> list:
        out, self.pending_detections = self.pending_detections, []
        return out

    def navigate(self, goal: Pose2D) -> FakeHandle:
        if self.current is not None:
            self.current.cancel()
        h = FakeHandle(goal, self.clock.now())
        if self.fail_next:
            h.doomed = self.fail_next.pop(0)
        self.handles.append(h)
        return h

    def stop(self) -> None:
        self.stops += 1
        if self.current is not None:
            self.current.cancel()

    def failure(self) -> FailureReason | None:
        return self.dead


@dataclass
class FakeRegion:
    """A robot tracker's inspection region as the server receives it (what ``observe`` reads of one)."""

    id: str
    x: float
    y: float
    support: int = 3
    first_seen: float = 0.0
    last_seen: float = 0.0
    state: str = "open"


@dataclass
class FakePlan:
    """A plan as the nodes read it: only its waypoints."""

    waypoints: list[Pose2D]


@dataclass
class FakeServer:
    """Records what the nodes ask of the search server."""

    plans: dict[str, FakePlan] = field(default_factory=dict)
    versions: dict[str, int] = field(default_factory=dict)
    released: list[tuple[str, object, bool]] = field(default_factory=list)
    failures: list[tuple[str, FailureReason]] = field(default_factory=list)
    replans: list[list[str] | None] = field(default_factory=list)
    replan_plans: dict[str, FakePlan] = field(default_factory=dict)
    finished: bool = False
    region_offers: list = field(default_factory=list)      # what offer_region hands out, in turn
    track_offers: list = field(default_factory=list)       # what offer_track hands out, in turn
    tracks_released: list[tuple[str, object, bool]] = field(default_factory=list)
    halted: list[object] = field(default_factory=list)      # claims handed back because the tree halted the visit
    tracks_decided: set[str] = field(default_factory=set)   # what track_decided answers True for
    poses: dict[str, Pose2D] = field(default_factory=dict)  # the team's latest poses (teammate_poses)

    def set_plan(self, robot: str, waypoints) -> None:
        self.plans[robot] = FakePlan([Pose2D(*w) for w in waypoints])
        self.versions[robot] = self.versions.get(robot, 0) + 1

    def plan_for(self, robot):
        return self.plans[robot]

    def teammate_poses(self, robot):
        return {n: p for n, p in self.poses.items() if n != robot}

    def plan_version(self, robot):
        return self.versions[robot]

    def release_region(self, robot, region_id, inspected, halted=False):
        self.released.append((robot, region_id, inspected))
        if halted:
            self.halted.append(region_id)

    def offer_region(self, robot, pose):
        return self.region_offers.pop(0) if self.region_offers else None

    def offer_track(self, robot, pose):
        return self.track_offers.pop(0) if self.track_offers else None

    def release_track(self, robot, track_id, inspected, halted=False):
        self.tracks_released.append((robot, track_id, inspected))
        if halted:
            self.halted.append(track_id)

    def track_decided(self, track_id):
        return track_id in self.tracks_decided

    def report_failure(self, robot, reason):
        self.failures.append((robot, reason))

    def request_replan(self, robots=None):
        self.replans.append(robots)
        for name, plan in self.replan_plans.items():
            self.plans[name] = plan
            self.versions[name] += 1
        return {}

    def done(self):
        return self.finished
