"""What a robot's behavior-tree nodes talk to: its plugin, its waypoint manager, the server, the clock.

Nodes stay thin: they read and call these objects and keep only their own navigation handle. The
context also records what the status view shows (state) and the last failure reason.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Protocol

from ..clock import Clock
from ..executive.waypoint_manager import WaypointManager
from ..robot import FailureReason, RobotPlugin


class ServerHandle(Protocol):
    """The part of live_bt.team.search_server.SearchServer the nodes call."""

    def plan_for(self, robot: str) -> Any: ...
    def plan_version(self, robot: str) -> int: ...
    def release_region(self, robot: str, region_id: Any, inspected: bool) -> None: ...
    def report_failure(self, robot: str, reason: FailureReason) -> None: ...
    def request_replan(self, robots: list[str] | None = None) -> dict: ...
    def done(self) -> bool: ...


@dataclass
class RobotContext:
    """One robot's view of the mission, shared by every node of its tree."""

    name: str
    robot: RobotPlugin
    clock: Clock
    waypoints: WaypointManager
    server: ServerHandle
    state: str = "starting"                 # what the status view prints: covering, inspecting, recovering, ...
    last_failure: FailureReason | None = None
    failed: bool = False                    # set once ReportFailure has run: the robot is out of the mission
    recoveries: int = 0
    progress: int = 0                       # goals reached so far (global and priority waypoints)
    events: list[tuple[float, str]] = field(default_factory=list)

    def event(self, text: str) -> None:
        """Record a notable step (shown in progress lines and kept in the run log)."""
        self.events.append((self.clock.now(), text))
