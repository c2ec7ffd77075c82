"""Command-line arguments shared by ``live-bt`` and its ROS 2 commands: the mission and ``--robot NAME=PLUGIN``."""

from __future__ import annotations

import argparse

from .errors import LiveBtError


def add_mission_arg(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("mission", help="mission file, or the name of a shipped mission (live, live_short, ...)")


def add_robot_arg(parser: argparse.ArgumentParser, help: str = "run robot NAME on another plugin (repeatable)") -> None:
    parser.add_argument("--robot", action="append", metavar="NAME=PLUGIN", help=help)


def plugin_overrides(pairs: list[str] | None) -> dict[str, str]:
    """``--robot NAME=PLUGIN`` values as robot name -> plugin; malformed or repeated names are refused."""
    out: dict[str, str] = {}
    for pair in pairs or []:
        name, sep, plugin = pair.partition("=")
        if not sep or not name or not plugin:
            raise LiveBtError(f"--robot expects NAME=PLUGIN, got '{pair}'")
        if name in out:
            raise LiveBtError(f"--robot {name}=... given twice")
        out[name] = plugin
    return out
