"""Mission files: YAML with file:line:column marks, includes, validation, and the tree declarations."""

from __future__ import annotations

from ..errors import ValidationFailed
from .loader import Mission, RobotEntry, load_mission, resolve_mission, shipped_missions

__all__ = ["Mission", "RobotEntry", "ValidationFailed", "load_mission", "resolve_mission", "shipped_missions"]
