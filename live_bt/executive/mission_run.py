"""Run a mission: world, clock, robot plugins, LIVE perception, the search server, one tree per robot.

``run_mission`` ticks every robot's behavior tree on the mission clock until every target is found,
the team has finished or failed, or the time limit passes, then writes the run directory (result.json,
plots, bag) through live_bt.results.writer and returns the result record.
"""

from __future__ import annotations

import os
import re
import sys
import time
from collections.abc import Callable
from difflib import get_close_matches
from pathlib import Path
from typing import Any

from ..bt.context import RobotContext
from ..clock import SimClock, WallClock
from ..errors import InputError, LiveBtError, SourceLocation
from ..geometry import Pose2D
from ..mission.loader import Mission, load_mission
from ..mission.tree_spec import build_tree
from ..plugins import load_plugin
from ..robot import FailureReason, PluginContext
from .runtime import RobotRuntime, observed_fn
from .waypoint_manager import WaypointManager

Progress = Callable[[dict[str, Any]], None]


def _choice(value: int | None, default: int, options: list, what: str, flag: str) -> int:
    k = default if value is None else int(value)
    if not 0 <= k < len(options):
        raise InputError(f"{what} {k} does not exist: the world has {len(options)} (0..{len(options) - 1})",
                         SourceLocation("command line"), flag)
    return k


def _sim_truth_pose(context: PluginContext, name: str):
    """A function giving the simulator's true pose of ``name`` (None when the plugin is not simulated)."""
    def truth() -> Pose2D | None:
        sim = context.shared.get("sim_world")
        robots = getattr(sim, "robots", None)
        if sim is None or (isinstance(robots, dict) and name not in robots):
            return None                    # not simulated (e.g. --robot a1=a1 beside simulated robots)
        for attr in ("true_pose", "truth_pose"):
            fn = getattr(sim, attr, None)
            if callable(fn):
                return fn(name)
        body = robots.get(name) if isinstance(robots, dict) else None
        for attr in ("true_pose", "pose", "truth"):
            p = getattr(body, attr, None)
            p = p() if callable(p) else p
            if isinstance(p, Pose2D):
                return p
        return None
    return truth


def _hint(message: str) -> str:
    """A 'did you mean' for a plugin's "unknown ... ['x']; valid: [...]" message (plugins only list names)."""
    m = re.search(r"\[([^\]]*)\][^\[]*valid[^\[]*\[([^\]]*)\]", message)
    if not m:
        return ""
    unknown = re.findall(r"'([^']+)'", m.group(1))
    valid = re.findall(r"'([^']+)'", m.group(2))
    hints = [f"'{u}' -> '{close[0]}'" for u in unknown if (close := get_close_matches(u, valid, n=1))]
    return f" Did you mean {', '.join(hints)}?" if hints else ""


def _refused(entry, call):
    """``call()``, with a plugin's complaint about its params turned into an InputError at their location."""
    try:
        return call()
    except InputError as exc:
        raise InputError(exc.message, entry.params_loc, f"params.{exc.key}" if exc.key else "params") from None
    except (KeyError, ValueError, TypeError) as exc:
        msg = str(exc.args[0] if exc.args else exc)
        raise InputError(f"plugin '{entry.plugin}' refused its parameters: {msg}{_hint(msg)}",
                         entry.params_loc, "params") from None


def _make_robots(mission: Mission, world, targets: list[str], ic: int, context: PluginContext):
    from ..coverage.team import RobotSpec

    plugins, specs = {}, []
    start_poses = world.initial_conditions[ic] if world.initial_conditions else {}
    for entry in mission.team:
        params = dict(entry.params)
        start = start_poses.get(entry.name)
        if "start" in params:
            s = params["start"]
            start = Pose2D(float(s[0]), float(s[1]), float(s[2]) if len(s) > 2 else 0.0)
        if start is None:
            raise InputError(f"robot '{entry.name}' has no start pose in initial condition {ic}", entry.loc, "name")
        if entry.plugin == "sim":
            # the simulator needs the start pose and the run's target set; real robots localize themselves
            params.setdefault("start", [start.x, start.y, start.yaw])
            params.setdefault("active_targets", list(targets))
        factory = load_plugin(entry.plugin)
        plugins[entry.name] = _refused(entry, lambda f=factory, e=entry, p=params: f(e.name, e.model, p, context))
        specs.append(RobotSpec.from_model(entry.name, start, entry.model))
    return plugins, specs


def check_plugin_params(mission: Mission, initial_condition: int = 0) -> None:
    """Check every robot's ``params`` without running: bad ones fail at validation, naming the file and line.

    A plugin module may offer ``check_params(model, params)`` beside its factory (the A1 does); it is
    called when present. Simulated robots are built once in a throwaway world. Other hardware plugins
    are not created here: that could open devices or networks.
    """
    for entry in mission.team:
        factory = load_plugin(entry.plugin)
        check = getattr(sys.modules.get(getattr(factory, "__module__", ""), None), "check_params", None)
        if callable(check) and entry.plugin != "sim":
            _refused(entry, lambda e=entry, c=check: c(e.model, dict(e.params)))
    world = mission.world
    if world is None or not any(e.plugin == "sim" for e in mission.team):
        return
    sim_only = Mission(**{**mission.__dict__, "team": [e for e in mission.team if e.plugin == "sim"]})
    targets = list(world.target_sets[0]) if world.target_sets else list(world.targets)
    ic = min(initial_condition, max(len(world.initial_conditions) - 1, 0))
    context = PluginContext(clock=SimClock(), world=world, seed=0, shared={},
                            options={"initial_condition": ic, "targets": targets})
    plugins, _ = _make_robots(sim_only, world, targets, ic, context)
    for plugin in plugins.values():
        plugin.close()


check_simulated_params = check_plugin_params   # earlier name


def _make_server(mission: Mission, world, specs, targets, clock, seed):
    from ..team.search_server import SearchServer, ServerConfig

    srv = mission.server
    config = ServerConfig(setting=mission.setting, live=bool(mission.live["enabled"]),
                          reallocate_on_failure=srv["reallocate_on_failure"],
                          heartbeat_timeout=srv["heartbeat_timeout"], grid_resolution=srv["grid_resolution"],
                          search_map=dict(srv["search_map"]), regions=dict(srv["regions"]),
                          viewpoint=dict(srv["viewpoint"]), plan_seed=int(seed))
    return SearchServer(world, specs, config, clock, targets=targets)


def _perception(mission: Mission, world, name: str):
    if not mission.live["enabled"]:
        return None, None
    from ..perception.feature_classifier import ClassifierParams, FeatureClassifier
    from ..perception.region_tracker import RegionParams, RegionTracker

    classifier = FeatureClassifier(world.map, ClassifierParams.from_dict(mission.live["classifier"]))
    regions = RegionTracker(RegionParams.from_dict(mission.live["regions"]), id_prefix=f"{name}:")
    return classifier, regions


def experiment_setting(mission: Mission) -> str:
    """The paper's setting name of a mission: lidar_cpp, visual_cpp, live, or live_realloc."""
    if not mission.live["enabled"]:
        return mission.setting
    return "live_realloc" if mission.server["reallocate_on_failure"] else "live"


class MissionRun:
    """A mission being run; ``step()`` advances one tick, ``run()`` to the end. Built by ``run_mission``."""

    def __init__(self, mission: Mission, seed: int, initial_condition: int, target_set: int,
                 time_limit: float | None = None):
        from ..results.run_log import RunLog

        self.mission = mission
        world = mission.world
        if world is None:
            from ..world.loader import load_world

            world = mission.world = load_world(mission.world_path)
        self.world = world
        self.seed, self.ic, self.target_set = seed, initial_condition, target_set
        self.targets = list(world.target_sets[target_set]) if world.target_sets else list(world.targets)
        run = mission.run
        self.clock = SimClock() if run["clock"] == "sim" else WallClock()
        self.dt = 1.0 / run["tick_rate"]
        self.perception_period = 1.0 / run["perception_rate"]
        self.time_limit = run["time_limit"] if time_limit is None else float(time_limit)
        self.context = PluginContext(clock=self.clock, world=world, seed=seed, shared={},
                                     options={"initial_condition": initial_condition, "targets": self.targets})
        self.plugins, specs = _make_robots(mission, world, self.targets, initial_condition, self.context)
        self.server = _make_server(mission, world, specs, self.targets, self.clock, seed)
        self.server.initial_plans()
        self.log = RunLog(world)
        self.runtimes: list[RobotRuntime] = []
        team_poses: dict[str, Pose2D] = {}          # each runtime's latest pose, for its teammates' trackers
        live = mission.live
        for entry in mission.team:
            wpm = WaypointManager(live["min_priority_interval"], live["skip_observed"],
                                  observed_fn(self.server, mission.setting, 1.0, live["observed_fraction"]))
            ctx = RobotContext(entry.name, self.plugins[entry.name], self.clock, wpm, self.server)
            tree = build_tree(mission.tree, ctx)
            classifier, regions = _perception(mission, world, entry.name)
            self.runtimes.append(RobotRuntime(entry.name, self.plugins[entry.name], ctx, tree, self.server, self.log,
                                              classifier, regions, _sim_truth_pose(self.context, entry.name),
                                              team_poses))
        self.next_perception = 0.0
        self.end_reason: str | None = None
        self.ticks = 0
        self.events: list[tuple[float, str]] = []
        self._found_before = 0
        self._announced: set[str] = set()

    def step(self) -> str | None:
        """One tick of the whole team; returns why the mission ended, or None while it goes on."""
        now = self.clock.now()
        if now + 1e-9 >= self.next_perception:
            self.next_perception += self.perception_period
            self._localization_step(now)
        for rt in self.runtimes:
            n_events = len(rt.ctx.events)
            rt.tick(now)
            for t, text in rt.ctx.events[n_events:]:
                self._event(t, f"{rt.name}: {text}")
        self.ticks += 1
        self._announce_found(now)
        if self.server.done():
            return "all_targets_found"
        if all(rt.idle() or rt.ctx.failed for rt in self.runtimes):
            return "team_failed" if all(rt.ctx.failed for rt in self.runtimes) else "coverage_complete"
        if now >= self.time_limit:
            return "time_limit"
        self.clock.advance(self.dt)
        return None

    def _localization_step(self, now: float) -> None:
        """Every robot's localization step, the server's heartbeat check, and the team-level records."""
        for rt in self.runtimes:
            if not rt.ctx.failed:               # a robot out of the mission no longer feeds the server
                rt.localize(now)
        by_name = {rt.name: rt for rt in self.runtimes}
        for name in self.server.check_heartbeats(now):
            by_name[name].lost(FailureReason.COMMS_LOST)
            self._event(now, f"{name}: no heartbeat for {self.server.config.heartbeat_timeout:.0f} s (comms lost)")
        for rt in self.runtimes:
            rt.log_plan(now)
        self.log.entropy(now, self.server.entropy())
        self.log.search_map(now, self.server.search_map.to_occupancy_data, self.server.grid.resolution,
                            self.server.grid.origin)      # exported only when the 1 Hz throttle keeps it
        if self.mission.live["enabled"]:
            self.log.regions(now, self.server.regions())

    def _announce_found(self, now: float) -> None:
        found = self.server.found_targets()
        if len(found) > self._found_before:
            self._found_before = len(found)
            for target, det in found.items():
                if target not in self._announced:
                    self._announced.add(target)
                    self._event(now, f"{det.robot} found {target}")

    def _event(self, t: float, text: str) -> None:
        self.events.append((t, text))
        self.log.event(t, text)

    def snapshot(self) -> dict[str, Any]:
        return {"mission": self.mission.name, "t": self.clock.now(), "found": len(self.server.found_targets()),
                "total": len(self.targets), "entropy": float(self.server.entropy()),
                "robots": [rt.status() for rt in self.runtimes], "events": self.events}

    def run(self, progress: Progress | None = None) -> str:
        while True:
            reason = self.step()
            if progress is not None:
                progress(self.snapshot())
            if reason is not None:
                break
        self.end_reason = reason
        for rt in self.runtimes:
            rt.log_plan(self.clock.now())
            rt.plugin.stop()
        self._event(self.clock.now(), f"mission ended: {reason.replace('_', ' ')}")
        return reason

    def result(self) -> dict[str, Any]:
        from ..results.result_record import build_result

        sim = self.context.shared.get("sim_world")
        truth = getattr(sim, "truth", None) if sim is not None else None
        kinds = {e.name: e.model.kind for e in self.mission.team}
        return build_result(setting=experiment_setting(self.mission), seed=self.seed, world=self.world,
                            initial_condition=self.ic, target_set=self.target_set, targets=self.targets,
                            run_log=self.log, server=self.server, kinds=kinds, truth=truth,
                            end_time=self.clock.now(), end_reason=self.end_reason,
                            extra={"mission": self.mission.name, "ticks": self.ticks})

    def close(self) -> None:
        for plugin in self.plugins.values():
            try:
                plugin.close()
            except Exception:  # noqa: BLE001 - closing must not hide the run's result
                pass


def prepare_run(mission: Mission | str | os.PathLike, seed: int | None = None, initial_condition: int | None = None,
                targets: int | None = None, overrides: dict[str, str] | None = None,
                time_limit: float | None = None) -> MissionRun:
    """Load (if needed) and set up a mission run without ticking it."""
    if not isinstance(mission, Mission):
        mission = load_mission(mission, overrides=overrides)
    elif overrides:
        mission = load_mission(mission.path, overrides=overrides)
    world = mission.world
    if world is None:
        from ..world.loader import load_world

        world = mission.world = load_world(mission.world_path)
    run = mission.run
    ic = _choice(initial_condition, run["initial_condition"], list(world.initial_conditions), "initial condition",
                 "--initial-condition")
    ts = _choice(targets, run["targets"], list(world.target_sets), "target set", "--targets")
    seed = run["seed"] if seed is None else int(seed)
    return MissionRun(mission, seed, ic, ts, time_limit)


def run_mission(mission: Mission | str | os.PathLike, seed: int | None = None, initial_condition: int | None = None,
                targets: int | None = None, out_dir: str | os.PathLike | None = None,
                overrides: dict[str, str] | None = None, progress: Progress | None = None,
                time_limit: float | None = None, plots: bool = True, bag: bool = True) -> dict[str, Any]:
    """Run a mission to its end in simulation (or on hardware with wall clock) and return result.json's content.

    ``mission``: a Mission, a path or a shipped mission name; ``targets``: index of the world's target
    set; ``overrides``: robot name -> plugin; ``progress(snapshot)`` is called every tick; the run
    directory is written to ``out_dir`` when given.
    """
    wall0 = time.perf_counter()
    run = prepare_run(mission, seed, initial_condition, targets, overrides, time_limit)
    try:
        run.run(progress)
        result = run.result()
    finally:
        run.close()
    result["wall_time"] = round(time.perf_counter() - wall0, 3)
    if out_dir is not None:
        from ..results.writer import write_run

        path = write_run(Path(out_dir), run.log, result, world=run.world, plots=plots, bag=bag)
        result["out_dir"] = str(path)
    return result


__all__ = ["MissionRun", "prepare_run", "run_mission", "experiment_setting", "LiveBtError"]
