"""The paper's Waypoint Manager (section II-C): a finite state machine over one robot's global path.

It hands out the next global waypoint once the current one is reached, receives priority waypoints
(views of inspection regions) at every localization step but inserts at most one every
``min_priority_interval`` seconds (the paper's tunable maximum rate), and after the visit resumes the
global path where it left off. It also keeps which global waypoints are passed over and why: already
observed (``skip_observed``), or failed navigation as a follower's ``SkipPolicy`` allows.
"""

from __future__ import annotations

import enum
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

from ..geometry import Pose2D
from ..robot import FailureReason


class WaypointState(enum.Enum):
    IDLE = "idle"            # no global path yet
    FOLLOWING = "following"  # heading for global waypoint ``index``
    PRIORITY = "priority"    # visiting a priority waypoint; the global index is kept for the resume
    DONE = "done"            # every global waypoint reached (or skipped)


class SkipReason(enum.Enum):
    OBSERVED = "observed"          # its area is already observed (skip_observed)
    UNREACHABLE = "unreachable"    # the navigator reported it unreachable
    FAILING = "failing"            # its navigation failed SkipPolicy.after_failures times


@dataclass(frozen=True)
class SkipPolicy:
    """When a global waypoint whose navigation failed is passed over instead of the failure standing."""

    unreachable: bool = True       # pass over a waypoint the navigator reports unreachable
    after_failures: int = 0        # pass over one whose navigation failed this many times (0: never)


@dataclass(frozen=True)
class Skip:
    """One global waypoint passed over: its index in the plan, why, and (FAILING) after how many failures."""

    index: int
    why: SkipReason
    failures: int = 0


@dataclass(frozen=True)
class PriorityWaypoint:
    """A pose from which the camera sees an inspection region (as the server's offer_region returns it)."""

    region_id: Any
    pose: Pose2D


class WaypointManager:
    """FSM: IDLE -> FOLLOWING <-> PRIORITY -> ... -> DONE.

    ``observed(pose) -> bool`` (optional) says whether a global waypoint's area is already observed;
    with ``skip_observed`` such waypoints are passed over when advancing. ``skips`` lists every
    waypoint passed over, in order.
    """

    def __init__(self, min_priority_interval: float = 30.0, skip_observed: bool = False,
                 observed: Callable[[Pose2D], bool] | None = None):
        if min_priority_interval < 0:
            raise ValueError("min_priority_interval must be >= 0")
        self.min_priority_interval = float(min_priority_interval)
        self.skip_observed = skip_observed
        self.observed = observed
        self.state = WaypointState.IDLE
        self.waypoints: list[Pose2D] = []
        self.index = 0
        self.plan_version: int | None = None
        self.priority: PriorityWaypoint | None = None
        self.last_priority_time: float | None = None
        self.priority_count = 0
        self.skips: list[Skip] = []
        self._failures: dict[tuple[int | None, int], int] = {}   # (plan version, waypoint index) -> failures
        self.history: list[tuple[str, Any]] = []   # ("global", i) / ("priority", region_id): visit order

    # --- global path -------------------------------------------------------------------------
    def set_path(self, waypoints: Sequence[Pose2D], version: int | None = None) -> None:
        """A new global path (initial or replanned): start from its first waypoint."""
        self.waypoints = list(waypoints)
        self.index = 0
        self.plan_version = version
        self._skip_observed()
        if self.state is not WaypointState.PRIORITY:
            self.state = WaypointState.FOLLOWING if self.index < len(self.waypoints) else WaypointState.DONE

    def current_global(self) -> Pose2D | None:
        """The global waypoint the robot is heading for (also while a priority visit interrupts it)."""
        return self.waypoints[self.index] if self.index < len(self.waypoints) else None

    def current_goal(self) -> Pose2D | None:
        """Where the robot should drive now: the priority waypoint if one is active, else the global one."""
        if self.state is WaypointState.PRIORITY and self.priority is not None:
            return self.priority.pose
        return self.current_global()

    def reached(self) -> Pose2D | None:
        """The current global waypoint was reached: advance (skipping observed ones); the next, or None at the end."""
        if self.index < len(self.waypoints):
            self.history.append(("global", self.index))
            self.index += 1
        self._skip_observed()
        if self.index >= len(self.waypoints):
            if self.state is not WaypointState.PRIORITY:
                self.state = WaypointState.DONE
            return None
        return self.waypoints[self.index]

    def navigation_failed(self, reason: FailureReason | None, policy: SkipPolicy) -> Skip | None:
        """Navigation to the current global waypoint failed: pass it over (advancing as ``reached`` does) when
        ``policy`` allows, and say so; None when the failure stands. The caller checks the robot is healthy."""
        if reason is FailureReason.UNREACHABLE and policy.unreachable:
            skip = Skip(self.index, SkipReason.UNREACHABLE)
        else:
            key = (self.plan_version, self.index)
            failures = self._failures[key] = self._failures.get(key, 0) + 1
            if not (policy.after_failures and failures >= policy.after_failures):
                return None
            skip = Skip(self.index, SkipReason.FAILING, failures)
        self.skips.append(skip)
        self.reached()
        return skip

    def skip_count(self, why: SkipReason | None = None) -> int:
        """How many global waypoints were passed over (for ``why``, or for any reason)."""
        return sum(1 for s in self.skips if why is None or s.why is why)

    def _skip_observed(self) -> None:
        if not (self.skip_observed and self.observed):
            return
        # never skip the last waypoint: the path still has to end somewhere sensible
        while self.index < len(self.waypoints) - 1 and self.observed(self.waypoints[self.index]):
            self.skips.append(Skip(self.index, SkipReason.OBSERVED))
            self.index += 1

    @property
    def remaining(self) -> int:
        return max(0, len(self.waypoints) - self.index)

    @property
    def done(self) -> bool:
        return self.state is WaypointState.DONE

    # --- priority waypoints ------------------------------------------------------------------
    def ready_for_priority(self, now: float) -> bool:
        """Would a priority waypoint offered now be inserted? (following, and the rate limit has elapsed)."""
        if self.state is not WaypointState.FOLLOWING or self.priority is not None:
            return False
        return (self.last_priority_time is None
                or now - self.last_priority_time >= self.min_priority_interval - 1e-9)

    def offer(self, waypoint: PriorityWaypoint | None, now: float) -> bool:
        """Receive a priority waypoint (called each localization step); True when it was inserted."""
        if waypoint is None or not self.ready_for_priority(now):
            return False
        self.priority = waypoint
        self.state = WaypointState.PRIORITY
        self.last_priority_time = now
        self.priority_count += 1
        return True

    @property
    def has_priority(self) -> bool:
        return self.state is WaypointState.PRIORITY and self.priority is not None

    def priority_done(self) -> PriorityWaypoint | None:
        """The priority visit ended (reached, failed or abandoned): resume the global path where it left off."""
        pw = self.priority
        if pw is not None:
            self.history.append(("priority", pw.region_id))
        self.priority = None
        if self.state is WaypointState.PRIORITY:
            self.state = WaypointState.FOLLOWING if self.index < len(self.waypoints) else WaypointState.DONE
        return pw
