"""What a robot's behavior-tree nodes talk to: its plugin, its waypoint manager, the server, the clock.

Nodes stay thin: they read and call these objects and keep only their own navigation handle. The
context also records what the status view shows (state) and the last failure reason.
"""

from __future__ import annotations

from dataclasses import dataclass, field

from ..clock import Clock
from ..executive.waypoint_manager import WaypointManager
from ..robot import FailureReason, RobotPlugin
from ..team.port import ServerPort


@dataclass
class RobotContext:
    """One robot's view of the mission, shared by every node of its tree."""

    name: str
    robot: RobotPlugin
    clock: Clock
    waypoints: WaypointManager
    server: ServerPort
    state: str = "starting"                 # what the status view prints: covering, inspecting, recovering, ...
    last_failure: FailureReason | None = None
    failed: bool = False                    # set once ReportFailure has run: the robot is out of the mission
    recoveries: int = 0
    progress: int = 0                       # goals reached so far (global and priority waypoints)
    events: list[tuple[float, str]] = field(default_factory=list)

    def event(self, text: str) -> None:
        """Record a notable step (shown in progress lines and kept in the run log)."""
        self.events.append((self.clock.now(), text))
