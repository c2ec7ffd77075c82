"""Building a run from a mission: its choice (initial condition, target set, seed), plugins, server and runtimes.

The in-process runner (MissionRun) and the ROS 2 processes (``live-bt server``, ``robot``, ``sim-ros``)
all assemble through here, so one mission file gives every one of them the same robots, the same server
and the same end-of-mission rule (``mission_end``).
"""

from __future__ import annotations

import os
from dataclasses import dataclass, replace
from functools import partial

import numpy as np

from ..bt.context import RobotContext
from ..clock import Clock, SimClock
from ..coverage.team import RobotSpec
from ..errors import InputError, SourceLocation
from ..geometry import Pose2D
from ..mission.loader import Mission, RobotEntry, load_mission
from ..mission.plugin_params import refused
from ..mission.tree_spec import build_tree
from ..perception.feature_classifier import ClassifierParams, FeatureClassifier
from ..perception.region_tracker import RegionParams, RegionTracker
from ..plugins import load_plugin
from ..robot import PluginContext, RobotPlugin
from ..team.search_map import SearchMap, SearchMapParams
from ..team.search_server import SearchServer, ServerConfig
from ..world.loader import load_world
from .run_world import run_world
from .runtime import RobotRuntime
from .waypoint_manager import WaypointManager


@dataclass(frozen=True)
class RunChoice:
    """The mission with its world loaded, and the run's seed, initial condition and target set (the paper's
    1-based numbers: IC1 is ``initial_condition == 1``, the world's first initial condition)."""

    mission: Mission
    world: object
    seed: int
    initial_condition: int
    target_set: int
    targets: list[str]

    def starts(self) -> dict:
        """Robot name -> start pose of the run's initial condition (empty when the world has none)."""
        ics = self.world.initial_conditions
        return dict(ics[self.initial_condition - 1]) if ics else {}


def _number(value: int | None, default: int, options: list, what: str, flag: str) -> int:
    """The 1-based number of one of ``options``, checked."""
    k = default if value is None else int(value)
    if not 1 <= k <= len(options):
        raise InputError(f"{what} {k} does not exist: the world has {len(options)} (1..{len(options)})",
                         SourceLocation("command line"), flag)
    return k


def choose_run(mission: Mission | str | os.PathLike, seed: int | None = None, initial_condition: int | None = None,
               targets: int | None = None, overrides: dict[str, str] | None = None) -> RunChoice:
    """Load the mission (if needed) and its world, and pick the run: the mission's defaults unless given."""
    if not isinstance(mission, Mission):
        mission = load_mission(mission, overrides=overrides)
    elif overrides:
        mission = load_mission(mission.path, overrides=overrides)
    if mission.world is None:
        mission.world = load_world(mission.world_path)
    world, run = mission.world, mission.run
    ic = _number(initial_condition, run["initial_condition"], list(world.initial_conditions), "initial condition",
                 "--initial-condition")
    ts = _number(targets, run["targets"], list(world.target_sets), "target set", "--targets")
    names = list(world.target_sets[ts - 1]) if world.target_sets else list(world.targets)
    return RunChoice(mission, world, run["seed"] if seed is None else int(seed), ic, ts, names)


def with_team(choice: RunChoice, team: list[RobotEntry]) -> RunChoice:
    """The same run with only ``team`` (e.g. the robots one process simulates)."""
    return replace(choice, mission=replace(choice.mission, team=list(team)))


def start_pose(choice: RunChoice, entry: RobotEntry) -> Pose2D:
    """The robot's start: its ``start`` param, else its pose in the run's initial condition."""
    if "start" in entry.params:
        s = entry.params["start"]
        return Pose2D(float(s[0]), float(s[1]), float(s[2]) if len(s) > 2 else 0.0)
    start = choice.starts().get(entry.name)
    if start is None:
        raise InputError(f"robot '{entry.name}' has no start pose in initial condition {choice.initial_condition}",
                         entry.loc, "name")
    return start


def team_specs(choice: RunChoice) -> list[RobotSpec]:
    """What the coverage planner knows of each robot: name, start, model."""
    return [RobotSpec.from_model(e.name, start_pose(choice, e), e.model) for e in choice.mission.team]


def plugin_context(choice: RunChoice, clock: Clock) -> PluginContext:
    """The run as plugins see it (one per run; ``for_robot`` adds each robot's start)."""
    return PluginContext(clock=clock, world=choice.world, seed=choice.seed, targets=tuple(choice.targets))


def build_robot(choice: RunChoice, entry: RobotEntry, context: PluginContext,
                plugin: type[RobotPlugin] | None = None, params: dict | None = None) -> RobotPlugin:
    """Robot ``entry`` of the run, built by its plugin class (or by ``plugin`` with ``params``, to reach it)."""
    cls = plugin or load_plugin(entry.plugin)
    params = dict(entry.params if params is None else params)
    ctx = context.for_robot(start_pose(choice, entry))
    return refused(entry.plugin, entry.params_loc, lambda: cls.create(entry.name, entry.model, params, ctx))


def build_robots(choice: RunChoice, context: PluginContext) -> dict[str, RobotPlugin]:
    """Every robot of the team, in team order (a simulator's draws follow that order)."""
    return {e.name: build_robot(choice, e, context) for e in choice.mission.team}


def check_plugin_params(mission: Mission, initial_condition: int = 1) -> None:
    """Build the simulated robots once in a throwaway run: what only the whole team shows (world params that
    disagree, start poses) fails at validation, naming the file and line. Each plugin's own ``check_params``
    ran in ``load_mission``."""
    simulated = [e for e in mission.team if load_plugin(e.plugin).simulated]
    if mission.world is None or not simulated:
        return
    world = mission.world
    ic = min(initial_condition, max(len(world.initial_conditions), 1))
    targets = list(world.target_sets[0]) if world.target_sets else list(world.targets)
    choice = RunChoice(replace(mission, team=simulated), world, 0, ic, 1, targets)
    for plugin in build_robots(choice, plugin_context(choice, SimClock())).values():
        plugin.close()


def build_server(choice: RunChoice, clock: Clock) -> SearchServer:
    """The run's SearchServer, configured from the mission's ``server`` and ``objects`` sections (an ``objects.count``
    of 0 looks for as many objects as the trial places: the one number of the truth the run is told)."""
    mission, srv = choice.mission, choice.mission.server
    objects = {"class": "suitcase", "count": 0, **(mission.objects or {})}
    config = ServerConfig(setting=mission.setting, live=bool(mission.live["enabled"]),
                          reallocate_on_failure=srv["reallocate_on_failure"],
                          heartbeat_timeout=srv["heartbeat_timeout"], grid_resolution=srv["grid_resolution"],
                          search_map=dict(srv["search_map"]), regions=dict(srv["regions"]),
                          viewpoint=dict(srv["viewpoint"]), tracks=dict(srv["tracks"]),
                          verify_after=srv["verify_after"], verify_claims=srv["verify_claims"],
                          object_class=objects["class"],
                          object_count=objects["count"] or max(len(choice.targets), 1), plan_seed=int(choice.seed))
    return SearchServer(run_world(choice.world), team_specs(choice), config, clock)


def local_search_map(choice: RunChoice) -> tuple[object, SearchMap]:
    """A grid and search map like the server's (same parameters), for a robot's own camera-seen layer."""
    srv = choice.mission.server
    grid = choice.world.static_grid(srv["grid_resolution"])
    segments = np.asarray(choice.world.map.segments, dtype=float).reshape(-1, 4)
    return grid, SearchMap(grid, SearchMapParams.from_dict(dict(srv["search_map"]), "search_map"),
                           los_segments=segments)


def build_runtime(choice: RunChoice, name: str, plugin: RobotPlugin, clock: Clock, server, run_log,
                  team_poses: dict[str, Pose2D] | None = None) -> RobotRuntime:
    """Robot ``name``'s runtime: its tree on a RobotContext, waypoint manager and (with LIVE) perception.

    ``server`` is the search server or a remote stand-in for it; the plugin's ``ground_truth`` feeds the log.
    """
    mission = choice.mission
    live = mission.live
    wpm = WaypointManager(live["min_priority_interval"], live["skip_observed"],
                          partial(server.waypoint_observed, radius=1.0, fraction=live["observed_fraction"]))
    ctx = RobotContext(name, plugin, clock, wpm, server)
    tree = build_tree(mission.tree, ctx)
    classifier = regions = None
    if live["enabled"]:
        classifier = FeatureClassifier(choice.world.map, ClassifierParams.from_dict(live["classifier"]))
        regions = RegionTracker(RegionParams.from_dict(live["regions"]), id_prefix=f"{name}:")
    return RobotRuntime(name, plugin, ctx, tree, server, run_log, classifier, regions, plugin.ground_truth,
                        team_poses)


def mission_end(now: float, time_limit: float, all_found: bool,
                team: list[tuple[bool, bool]] | None = None) -> str | None:
    """Why the mission is over, or None while it goes on: the one end-of-mission rule.

    ``team`` holds (idle, failed) per robot, when the caller sees the whole team: every robot idle or
    failed ends it (team_failed if all failed, else coverage_complete). Then the time limit.
    """
    if all_found:
        return "objects_confirmed"
    if team is not None and all(idle or failed for idle, failed in team):
        return "team_failed" if all(failed for _, failed in team) else "coverage_complete"
    if now >= time_limit:
        return "time_limit"
    return None
