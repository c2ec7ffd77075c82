"""What every process of the distributed setup builds the same way from the mission: run choice, team, server.

The server, robot and sim-ros processes load the same mission file, so they agree on the world, the
initial condition, the target set, the robots' specs and the seed without talking to each other.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

from ..geometry import Pose2D


@dataclass
class RunChoice:
    """The mission with its world loaded, and the run's seed, initial condition and target set."""

    mission: Any
    world: Any
    seed: int
    initial_condition: int
    target_set: int
    targets: list[str]


def choose_run(mission_name: str, seed: int | None = None, initial_condition: int | None = None,
               targets: int | None = None, overrides: dict[str, str] | None = None) -> RunChoice:
    from ..executive.mission_run import _choice
    from ..mission.loader import load_mission
    from ..world.loader import load_world

    mission = load_mission(mission_name, overrides=overrides)
    world = mission.world or load_world(mission.world_path)
    mission.world = world
    run = mission.run
    ic = _choice(initial_condition, run["initial_condition"], list(world.initial_conditions), "initial condition",
                 "--initial-condition")
    ts = _choice(targets, run["targets"], list(world.target_sets), "target set", "--targets")
    names = list(world.target_sets[ts]) if world.target_sets else list(world.targets)
    return RunChoice(mission, world, run["seed"] if seed is None else int(seed), ic, ts, names)


def start_pose(choice: RunChoice, entry) -> Pose2D:
    from ..errors import InputError

    if "start" in entry.params:
        s = entry.params["start"]
        return Pose2D(float(s[0]), float(s[1]), float(s[2]) if len(s) > 2 else 0.0)
    ics = choice.world.initial_conditions
    start = ics[choice.initial_condition].get(entry.name) if ics else None
    if start is None:
        raise InputError(f"robot '{entry.name}' has no start pose in initial condition {choice.initial_condition}",
                         entry.loc, "name")
    return start


def team_specs(choice: RunChoice) -> list:
    from ..coverage.team import RobotSpec

    return [RobotSpec.from_model(e.name, start_pose(choice, e), e.model) for e in choice.mission.team]


def build_server(choice: RunChoice, clock):
    """The SearchServer of the run, configured exactly as the in-process runner configures it."""
    from ..executive.mission_run import _make_server

    return _make_server(choice.mission, choice.world, team_specs(choice), choice.targets, clock, choice.seed)


def local_search_map(choice: RunChoice):
    """A search map like the server's (same grid and parameters), for a robot's own camera-seen layer."""
    import numpy as np

    from ..team.search_map import SearchMap, SearchMapParams

    srv = choice.mission.server
    grid = choice.world.static_grid(srv["grid_resolution"])
    segments = np.asarray(choice.world.map.segments, dtype=float).reshape(-1, 4)
    return grid, SearchMap(grid, SearchMapParams.from_dict(dict(srv["search_map"]), "search_map"),
                           los_segments=segments)
