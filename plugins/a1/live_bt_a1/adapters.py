"""The A1 base adapter kinds and ``make_adapter``, which builds the one the plugin's config names.

Kept apart from ``base_adapter`` (the interface every adapter imports) so the factory can import the adapters.
"""

from __future__ import annotations

from typing import Any

from .base_adapter import BaseAdapter
from .can_adapter import CanBaseAdapter, CanConfig
from .ros2_adapter import Ros2BaseAdapter, Ros2Config

ADAPTERS = ("can", "ros2")


def make_adapter(kind: str, config: dict[str, Any] | None, context: Any = None, name: str = "a1") -> BaseAdapter:
    """The adapter named ``kind`` ("can" or "ros2") built from its config mapping, for robot ``name``."""
    if kind == "can":
        return CanBaseAdapter(CanConfig.from_dict(config))
    if kind == "ros2":
        return Ros2BaseAdapter(Ros2Config.from_dict(config), context, robot=name)
    raise ValueError(f"A1 'adapter' must be one of {list(ADAPTERS)}, got {kind!r}")
