"""Mission files: YAML with file:line:column marks, includes, validation, and the tree declarations.

The public names are imported lazily so that the node library (live_bt.bt) can use
live_bt.mission.fields without an import cycle.
"""

from __future__ import annotations

__all__ = ["Mission", "RobotEntry", "ValidationFailed", "load_mission", "resolve_mission", "shipped_missions"]


def __getattr__(name: str):
    if name == "ValidationFailed":
        from .problems import ValidationFailed

        return ValidationFailed
    if name in __all__:
        from . import loader

        return getattr(loader, name)
    raise AttributeError(name)
