"""Robot plugin discovery through the ``live_bt.robots`` entry-point group (name -> factory).

A factory is called as ``factory(name, model, params, context)`` and returns a RobotPlugin, where
``model`` is the RobotModel from the mission YAML, ``params`` the plugin's own mapping and
``context`` a PluginContext. A third party adds a robot by installing a distribution that declares

    [project.entry-points."live_bt.robots"]
    myrobot = "my_pkg.plugin:create"
"""

from __future__ import annotations

from collections.abc import Callable
from importlib.metadata import entry_points
from typing import Any

from .errors import PluginNotFoundError

GROUP = "live_bt.robots"


def installed_plugins() -> dict[str, Any]:
    """Entry points of every installed robot plugin, by name."""
    return {ep.name: ep for ep in entry_points(group=GROUP)}


def load_plugin(name: str) -> Callable[..., Any]:
    """The factory registered under ``name``; unknown names list the installed ones."""
    eps = installed_plugins()
    if name not in eps:
        from difflib import get_close_matches

        close = get_close_matches(name, list(eps), n=1)
        hint = f" Did you mean '{close[0]}'?" if close else ""
        raise PluginNotFoundError(
            f"no robot plugin named '{name}' in entry-point group '{GROUP}'. "
            f"Installed: {', '.join(sorted(eps)) or 'none'}.{hint}")
    return eps[name].load()
