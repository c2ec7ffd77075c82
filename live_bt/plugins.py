"""Robot plugin discovery through the ``live_bt.robots`` entry-point group (name -> RobotPlugin class).

Like python-can's interfaces: an entry point names a RobotPlugin subclass, whose classmethods
``check_params(model, params)`` and ``create(name, model, params, context)`` build it from the mission
(see robot.py for the optional hooks). A third party adds a robot by installing a distribution that declares

    [project.entry-points."live_bt.robots"]
    myrobot = "my_pkg.plugin:MyRobot"

The plugin of a mission robot that names none is declared the same way, in the ``live_bt.default_robot``
group (the shipped simulator declares itself there), so live_bt itself names no plugin.
"""

from __future__ import annotations

from difflib import get_close_matches
from importlib.metadata import EntryPoint, entry_points

from .errors import PluginContractError, PluginNotFoundError
from .robot import RobotPlugin

GROUP = "live_bt.robots"
DEFAULT_GROUP = "live_bt.default_robot"


def installed_plugins() -> dict[str, EntryPoint]:
    """Entry points of every installed robot plugin, by name."""
    return {ep.name: ep for ep in entry_points(group=GROUP)}


def default_plugin() -> str | None:
    """The plugin a mission robot gets when it names none: the one installed plugin declared in DEFAULT_GROUP.

    None (the robot must name its plugin) when no installed plugin, or more than one, declares itself the
    default: a choice between several would depend on installation order.
    """
    installed = installed_plugins()
    declared = {ep.name for ep in entry_points(group=DEFAULT_GROUP) if ep.name in installed}
    return declared.pop() if len(declared) == 1 else None


def load_plugin(name: str) -> type[RobotPlugin]:
    """The RobotPlugin class registered under ``name``; unknown names list the installed ones."""
    eps = installed_plugins()
    if name not in eps:
        close = get_close_matches(name, list(eps), n=1)
        hint = f" Did you mean '{close[0]}'?" if close else ""
        raise PluginNotFoundError(
            f"no robot plugin named '{name}' in entry-point group '{GROUP}'. "
            f"Installed: {', '.join(sorted(eps)) or 'none'}.{hint}")
    cls = eps[name].load()
    if not (isinstance(cls, type) and issubclass(cls, RobotPlugin)):
        raise PluginContractError(
            f"robot plugin '{name}' ({eps[name].value}) is {cls!r}, not a subclass of live_bt.robot.RobotPlugin: "
            f"the entry point must name the plugin class")
    return cls
