"""Camera detections of target objects, as the robot plugins report them."""

from __future__ import annotations

from dataclasses import dataclass

from .geometry import Pose2D


@dataclass(frozen=True)
class Detection:
    """A detector hit: which target (id or class), where it was estimated, when, by which robot."""

    target: str
    x: float
    y: float
    stamp: float
    robot: str
    confidence: float = 1.0
    robot_pose: Pose2D | None = None
