"""Checks on what the networked search server receives: bad, hostile or implausible input is dropped and counted.

``MessageGate`` holds the checks the server applies before anything reaches the SearchServer: the
robot name must be in the mission, positions must be finite and inside the map (plus a margin), FoV
polygons must not be larger than the robot's sensors allow, and each (robot, topic) stream is rate
limited by a token bucket so a flood cannot starve the server. On top of the form, what a robot
reports must be physically plausible for it: a pose no farther from its last one than its top speed
allows, FoVs around its pose, detections inside its camera's view, new regions within its lidar's
range. Every drop is counted by reason and logged (the first few of each kind, then every 100th),
and the server keeps running.
"""

from __future__ import annotations

import math
from collections import Counter
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from ..fov import FoV


class Rejected(ValueError):
    """A message the server will not use; ``reason`` is the counter it goes to."""

    def __init__(self, reason: str, detail: str):
        super().__init__(f"{reason}: {detail}")
        self.reason, self.detail = reason, detail


@dataclass
class GateLimits:
    """rate / burst: messages per second and bucket size per (robot, topic); margin around the map (m);
    fov_slack: how much larger than the model's own footprint a FoV may be; max_* bound list sizes."""

    rate: float = 50.0
    burst: float = 100.0
    margin: float = 1.0
    fov_slack: float = 1.5
    max_regions: int = 500
    max_detections: int = 100
    max_fovs: int = 4
    max_request_bytes: int = 65536
    # plausibility: a pose moves at most speed_slack x top speed x dt + pose_margin (m) from the last one;
    # a FoV's origin lies within fov_margin of the pose; a detection within the camera's range + view_margin
    # and its half field of view + view_angle_margin (rad); a new region within the lidar's range + view_margin
    speed_slack: float = 1.5
    pose_margin: float = 1.0
    fov_margin: float = 1.0
    view_margin: float = 1.0
    view_angle_margin: float = 0.35
    # per-robot request rates (per second, and burst) for the ops that cost the server most
    replan_rate: float = 0.2
    replan_burst: float = 2.0
    offer_rate: float = 25.0
    offer_burst: float = 50.0


class TokenBucket:
    def __init__(self, rate: float, burst: float, now: float):
        self.rate, self.burst, self.tokens, self.t = rate, burst, burst, now

    def take(self, now: float) -> bool:
        self.tokens = min(self.burst, self.tokens + max(0.0, now - self.t) * self.rate)
        self.t = now
        if self.tokens >= 1.0:
            self.tokens -= 1.0
            return True
        return False


class MessageGate:
    """See the module docstring. ``bounds`` = (xmin, ymin, xmax, ymax) of the map; ``fov_reach`` = robot ->
    largest distance (m) of a FoV vertex from the sensor its model allows; ``now`` a wall-time function."""

    def __init__(self, team: list[str], bounds: tuple[float, float, float, float], fov_reach: dict[str, float],
                 now: Callable[[], float], log: Callable[[str], None], limits: GateLimits | None = None):
        self.team = set(team)
        self.limits = limits or GateLimits()
        m = self.limits.margin
        self.bounds = (bounds[0] - m, bounds[1] - m, bounds[2] + m, bounds[3] + m)
        self.fov_reach = dict(fov_reach)
        self.now, self._log = now, log
        self.dropped: Counter[str] = Counter()
        self.accepted: Counter[str] = Counter()
        self._buckets: dict[tuple[str, str], TokenBucket] = {}

    # -- bookkeeping -----------------------------------------------------------------------------
    def drop(self, rej: Rejected, robot: str, topic: str) -> None:
        self.dropped[rej.reason] += 1
        n = self.dropped[rej.reason]
        if n <= 5 or n % 100 == 0:
            self._log(f"dropped a message on {topic} from '{robot}': {rej.reason} ({rej.detail}); "
                      f"{n} {rej.reason} drops so far")

    def accept(self, topic: str) -> None:
        self.accepted[topic] += 1

    def counters(self) -> dict[str, dict[str, int]]:
        return {"dropped": dict(self.dropped), "accepted": dict(self.accepted)}

    # -- checks ------------------------------------------------------------------------------------
    def robot(self, name: object) -> str:
        """``name`` if it is a robot of the team (it comes from a message: any JSON value)."""
        if not isinstance(name, str) or name not in self.team:
            raise Rejected("unknown_robot", f"'{str(name)[:40]}' is not in the mission (team: {sorted(self.team)})")
        return name

    def rate(self, robot: str, topic: str, rate: float | None = None, burst: float | None = None) -> None:
        """At most ``rate`` messages per second (default limits.rate) with bursts of ``burst`` per (robot, topic)."""
        key = (robot, topic)
        bucket = self._buckets.get(key)
        now = self.now()
        rate = self.limits.rate if rate is None else rate
        if bucket is None:
            bucket = self._buckets[key] = TokenBucket(rate, self.limits.burst if burst is None else burst, now)
        if not bucket.take(now):
            raise Rejected("flood", f"more than {rate:g} messages/s on {topic} from '{robot}'")

    def point(self, x: float, y: float, what: str) -> None:
        if not (math.isfinite(x) and math.isfinite(y)):
            raise Rejected("non_finite", f"{what} ({x}, {y})")
        x0, y0, x1, y1 = self.bounds
        if not (x0 <= x <= x1 and y0 <= y <= y1):
            raise Rejected("outside_map", f"{what} ({x:.2f}, {y:.2f}) outside the map")

    def fov(self, robot: str, fov: FoV) -> None:
        self.point(fov.origin[0], fov.origin[1], "FoV origin")
        poly = np.asarray(fov.polygon, dtype=float)
        reach = float(np.max(np.hypot(poly[:, 0] - fov.origin[0], poly[:, 1] - fov.origin[1])))
        allowed = self.fov_reach.get(robot, 0.0) * self.limits.fov_slack
        if not reach <= allowed or not fov.max_range <= allowed:
            raise Rejected("absurd_fov", f"{fov.kind} FoV reaching {reach:.1f} m (this robot's sensors allow "
                                         f"{allowed:.1f} m)")
        x = poly[:, 0]
        y = poly[:, 1]
        area = 0.5 * abs(float(np.dot(x, np.roll(y, -1)) - np.dot(y, np.roll(x, -1))))
        if area <= 1e-6:
            raise Rejected("absurd_fov", f"{fov.kind} FoV of zero area")

    def pose_step(self, pose, last, dt: float, speed: float) -> None:
        """``pose`` is reachable from ``last`` in ``dt`` s (mission time) at ``speed`` m/s (with the slack)."""
        self.point(pose.x, pose.y, "pose")
        allowed = self.limits.speed_slack * speed * max(dt, 0.0) + self.limits.pose_margin
        jump = math.hypot(pose.x - last.x, pose.y - last.y)
        if jump > allowed:
            raise Rejected("implausible_pose", f"pose {jump:.2f} m from the last one after {dt:.2f} s "
                                               f"(at most {allowed:.2f} m)")

    def fov_at(self, robot: str, fov: FoV, pose) -> None:
        """A FoV of the sizes the robot's sensors allow, its origin at the robot's pose."""
        self.fov(robot, fov)
        off = math.hypot(fov.origin[0] - pose.x, fov.origin[1] - pose.y)
        if off > self.limits.fov_margin:
            raise Rejected("implausible_fov", f"{fov.kind} FoV {off:.2f} m from the robot's pose")

    def in_view(self, x: float, y: float, pose, camera, what: str) -> None:
        """(x, y) inside the camera's view from ``pose`` (range + margin, half field of view + margin)."""
        self.point(x, y, what)
        dist = math.hypot(x - pose.x, y - pose.y)
        bearing = abs(math.remainder(math.atan2(y - pose.y, x - pose.x) - pose.yaw, math.tau))
        if dist > camera.max_range + self.limits.view_margin or (
                dist > self.limits.view_margin and bearing > camera.hfov / 2 + self.limits.view_angle_margin):
            raise Rejected("implausible_detection", f"{what} at {dist:.1f} m, {math.degrees(bearing):.0f} deg "
                                                    "from the robot's camera axis: not in its view")

    def within(self, x: float, y: float, pose, reach: float, what: str) -> None:
        """(x, y) within ``reach`` + margin of ``pose`` (a new region must be in the lidar's range)."""
        self.point(x, y, what)
        dist = math.hypot(x - pose.x, y - pose.y)
        if dist > reach + self.limits.view_margin:
            raise Rejected("implausible_region", f"{what} {dist:.1f} m from the robot (its lidar reaches {reach:g} m)")

    def count(self, n: int, limit: int, what: str) -> None:
        if n > limit:
            raise Rejected("too_many", f"{n} {what} in one message (limit {limit})")


def fov_reach(spec) -> float:
    """Largest vertex distance of the FoVs a robot's model produces (lidar rectangle corner, camera side)."""
    lidar, camera = spec.lidar, spec.camera
    lid = math.hypot(lidar.costmap_forward, lidar.costmap_half_width)
    cam = camera.max_range / max(math.cos(camera.hfov / 2.0), 1e-3)
    return max(lid, cam)
