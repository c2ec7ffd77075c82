"""Mission files: YAML with file:line:column marks, includes, validation, and the tree declarations."""

from __future__ import annotations

from .loader import Mission, RobotEntry, load_mission, resolve_mission, shipped_missions
from .problems import ValidationFailed

__all__ = ["Mission", "RobotEntry", "ValidationFailed", "load_mission", "resolve_mission", "shipped_missions"]
