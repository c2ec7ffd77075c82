"""The RobotPlugin contract (live_bt/robot.py, live_bt/plugins.py) as checks a robot plugin's own tests can run.

Subclass ``RobotPluginContract`` in a pytest file (``class TestMyRobot(RobotPluginContract): plugin = "myrobot"``),
or call ``check_robot_plugin(...)`` from any test runner; both run the same checks and fail with a
ContractViolation that names the rule broken.
"""

from __future__ import annotations

import inspect
import time
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from typing import Any, ClassVar

from live_bt.clock import SimClock
from live_bt.detection import Detection
from live_bt.errors import PluginError, UnknownParameterError
from live_bt.geometry import Pose2D
from live_bt.plugins import installed_plugins, load_plugin
from live_bt.robot import (
    FailureReason,
    NavigationHandle,
    NavStatus,
    PluginContext,
    PoseEstimate,
    RobotModel,
    RobotPlugin,
)
from live_bt.scan import LaserScan

#: the parameter name the contract passes to see that a plugin refuses names it does not know
UNKNOWN_KEY = "not_a_parameter_of_any_robot"


class ContractViolation(AssertionError):
    """A plugin broke a rule of the RobotPlugin contract; the message names the rule."""


def _require(ok: bool, rule: str) -> None:
    if not ok:
        raise ContractViolation(rule)


def _uses_default_check_params(cls: type[RobotPlugin]) -> bool:
    """True when ``cls`` keeps RobotPlugin's check_params, which leaves the checking to ``create``."""
    return getattr(cls.check_params, "__func__", None) is RobotPlugin.check_params.__func__


class RobotPluginContract:
    """The contract as test methods; pytest collects them in a ``Test*`` subclass (this base is not collected).

    Set ``plugin`` (an entry-point name in ``live_bt.robots``, then looked up by discovery, or the class),
    ``model`` and ``params``; override ``context()`` for the run a robot joins (clock, world, start) and
    ``advance()`` for how time moves on (the context's clock by ``dt``; a plugin on wall time also sleeps).
    Goals are placed relative to the first pose: ``near`` must end within ``settle`` clock seconds; ``far``
    is still running after one step (unless the plugin ends every goal at once) when cancel and stop are checked.
    ``call_limit`` is the wall time a call may take before it counts as blocking; ``create`` may open devices
    (and compile kernels) untimed, ``close`` has ``close_limit``.
    """

    plugin: ClassVar[str | type[RobotPlugin]]
    model: ClassVar[RobotModel | None] = None
    params: ClassVar[dict[str, Any]] = {}
    robot_name: ClassVar[str] = "contract_robot"
    dt: ClassVar[float] = 0.05
    settle: ClassVar[float] = 30.0
    near: ClassVar[tuple[float, float]] = (0.5, 0.0)
    far: ClassVar[tuple[float, float]] = (3.0, 0.0)
    call_limit: ClassVar[float] = 0.5
    close_limit: ClassVar[float] = 10.0

    # -- hooks a plugin's test overrides ---------------------------------------------------------------
    def context(self) -> PluginContext:
        """A fresh run for one robot: by default a SimClock and no world."""
        return PluginContext(clock=SimClock())

    def advance(self, robot: RobotPlugin, context: PluginContext, dt: float) -> None:
        """Move the run on by ``dt``."""
        context.clock.advance(dt)

    # -- the checks ------------------------------------------------------------------------------------
    def test_entry_point_names_a_robot_plugin_class(self) -> None:
        cls = self.plugin_class()
        _require(isinstance(cls, type) and issubclass(cls, RobotPlugin), f"{cls!r} is not a RobotPlugin subclass")
        _require(not inspect.isabstract(cls),
                 f"{cls.__name__} leaves abstract methods unimplemented: {sorted(cls.__abstractmethods__)}")
        if isinstance(self.plugin, str):
            _require(installed_plugins()[self.plugin].load() is cls,
                     f"entry point '{self.plugin}' does not name {cls.__name__}")

    def test_check_params_accepts_the_params(self) -> None:
        self._timed("check_params", lambda: self.plugin_class().check_params(self._model(), dict(self.params)))

    def test_an_unknown_parameter_is_refused(self) -> None:
        cls, bad = self.plugin_class(), {**self.params, UNKNOWN_KEY: 1}
        by_default = _uses_default_check_params(cls)
        what = "create (check_params is RobotPlugin's default)" if by_default else "check_params"
        try:
            if by_default:
                robot = cls.create(self.robot_name, self._model(), bad, self.context())
                robot.close()
            else:
                cls.check_params(self._model(), bad)
        except UnknownParameterError as exc:
            _require(UNKNOWN_KEY in exc.unknown, f"{what} refused the unknown key but named {exc.unknown}")
            return
        raise ContractViolation(f"{what} accepted the unknown parameter '{UNKNOWN_KEY}' "
                                f"(it must raise live_bt.errors.UnknownParameterError)")

    def test_create_returns_a_robot_plugin(self) -> None:
        with self.built() as (robot, _context):
            _require(isinstance(robot, RobotPlugin), f"create returned {type(robot).__name__}, not a RobotPlugin")
            _require(robot.name == self.robot_name, f"robot.name is {robot.name!r}, not {self.robot_name!r}")
            _require(isinstance(robot.model, RobotModel), f"robot.model is {type(robot.model).__name__}")

    def test_sensing_returns_the_declared_types(self) -> None:
        with self.built() as (robot, context):
            for _ in range(5):
                self.advance(robot, context, self.dt)
                pose, scan, detections = robot.pose(), robot.scan(), robot.detections()
                _require(pose is None or (isinstance(pose, PoseEstimate) and isinstance(pose.pose, Pose2D)),
                         f"pose() returned {pose!r}, not a PoseEstimate or None")
                _require(scan is None or isinstance(scan, LaserScan), f"scan() returned {type(scan).__name__}")
                _require(isinstance(detections, list) and all(isinstance(d, Detection) for d in detections),
                         f"detections() returned {detections!r}, not a list of Detection")

    def test_navigate_returns_a_handle_whose_first_outcome_stands(self) -> None:
        with self.built() as (robot, context):
            goal = self._goal(robot, self.near)
            handle = robot.navigate(goal)
            _require(isinstance(handle, NavigationHandle), f"navigate returned {type(handle).__name__}")
            _require(handle.goal == goal, f"the handle's goal is {handle.goal}, not {goal}")
            self._check_state(handle)
            done = self._run_until(robot, context, lambda: handle.status.done, self.settle)
            _require(done, f"a goal {self.near} m ahead did not end within {self.settle} s")
            self._check_state(handle)
            self._outcome_stands(robot, context, handle, handle.cancel)
            self._outcome_stands(robot, context, handle, robot.stop)

    def test_cancel_ends_a_running_goal_as_cancelled(self) -> None:
        with self.built() as (robot, context):
            handle = self._far_goal(robot, context)
            if not handle.status.done:   # else the plugin ends goals at once: that outcome must stand
                handle.cancel()
                _require((handle.status, handle.reason) == (NavStatus.CANCELLED, FailureReason.CANCELLED),
                         f"cancel() left the goal {handle.status.value} ({handle.reason})")
            self._outcome_stands(robot, context, handle, handle.cancel)

    def test_stop_cancels_the_current_goal(self) -> None:
        with self.built() as (robot, context):
            handle = self._far_goal(robot, context)
            if not handle.status.done:   # else the plugin ends goals at once: that outcome must stand
                robot.stop()
                _require(self._run_until(robot, context, lambda: handle.status.done, 5 * self.dt),
                         "stop() left the current goal running")
                _require(handle.status is NavStatus.CANCELLED,
                         f"stop() ended the goal {handle.status.value}, not cancelled")
            self._outcome_stands(robot, context, handle, robot.stop)

    def test_healthy_and_failure_agree(self) -> None:
        with self.built() as (robot, context):
            for _ in range(3):
                self.advance(robot, context, self.dt)
                failure, healthy = robot.failure(), robot.healthy()
                _require(failure is None or isinstance(failure, FailureReason),
                         f"failure() returned {failure!r}, not a FailureReason or None")
                _require(healthy == (failure is None), f"healthy() is {healthy} while failure() is {failure}")

    def test_close_is_idempotent(self) -> None:
        with self.built() as (robot, _context):
            self._timed("close", robot.close, self.close_limit)
            self._timed("close (again)", robot.close, self.close_limit)

    def test_no_method_blocks(self) -> None:
        with self.built() as (robot, context):
            robot.navigate(self._goal(robot, self.near))   # first use may compile or plan: not timed
            self.advance(robot, context, self.dt)
            for what, call in (("pose", robot.pose), ("scan", robot.scan), ("detections", robot.detections),
                               ("healthy", robot.healthy), ("failure", robot.failure)):
                self._timed(what, call)
            handle = self._timed("navigate", lambda: robot.navigate(self._goal(robot, self.far)))
            self._timed("status", lambda: handle.status)
            self._timed("cancel", handle.cancel)
            self._timed("stop", robot.stop)

    # -- helpers ---------------------------------------------------------------------------------------
    def plugin_class(self) -> type[RobotPlugin]:
        """The class under test: looked up through the entry points when ``plugin`` is a name."""
        if not isinstance(self.plugin, str):
            return self.plugin
        try:
            return load_plugin(self.plugin)
        except PluginError as exc:
            raise ContractViolation(str(exc)) from exc

    @contextmanager
    def built(self) -> Iterator[tuple[RobotPlugin, PluginContext]]:
        """A robot created through the class (as a run builds it) in a fresh context, given up to ``settle``
        for its first pose; closed afterwards."""
        context = self.context()
        robot = self.plugin_class().create(self.robot_name, self._model(), dict(self.params), context)
        try:
            self._run_until(robot, context, lambda: robot.pose() is not None, self.settle)
            yield robot, context
        finally:
            robot.close()

    def _model(self) -> RobotModel:
        return self.model if self.model is not None else RobotModel()

    def _timed(self, what: str, call: Callable[[], Any], limit: float | None = None) -> Any:
        limit = self.call_limit if limit is None else limit
        t0 = time.perf_counter()
        out = call()
        took = time.perf_counter() - t0
        _require(took <= limit, f"{what}() took {took:.3f} s (> {limit} s): plugin methods must not block")
        return out

    def _run_until(self, robot: RobotPlugin, context: PluginContext, done: Callable[[], bool],
                   seconds: float) -> bool:
        for _ in range(max(1, round(seconds / self.dt))):
            if done():
                return True
            self.advance(robot, context, self.dt)
        return bool(done())

    def _goal(self, robot: RobotPlugin, ahead: tuple[float, float]) -> Pose2D:
        """A goal ``ahead`` (m, in the robot's frame) of its pose (the origin while it has none)."""
        est = robot.pose()
        start = est.pose if est is not None else Pose2D(0.0, 0.0, 0.0)
        return start.compose(Pose2D(ahead[0], ahead[1], 0.0))

    def _far_goal(self, robot: RobotPlugin, context: PluginContext) -> NavigationHandle:
        handle = robot.navigate(self._goal(robot, self.far))
        self.advance(robot, context, self.dt)
        return handle

    def _outcome_stands(self, robot: RobotPlugin, context: PluginContext, handle: NavigationHandle,
                        poke: Callable[[], None]) -> None:
        """The ended ``handle`` keeps its outcome through ``poke()`` (a cancel, a stop) and a few steps."""
        outcome = (handle.status, handle.reason)
        poke()
        self._run_until(robot, context, lambda: False, 5 * self.dt)
        _require((handle.status, handle.reason) == outcome,
                 f"the outcome {outcome[0].value} ({outcome[1]}) became {handle.status.value} ({handle.reason})")

    @staticmethod
    def _check_state(handle: NavigationHandle) -> None:
        status, reason = handle.status, handle.reason
        _require(isinstance(status, NavStatus), f"status is {status!r}, not a NavStatus")
        _require(reason is None or isinstance(reason, FailureReason), f"reason is {reason!r}")
        _require(status in (NavStatus.FAILED, NavStatus.CANCELLED) or reason is None,
                 f"a {status.value} goal has the reason {reason}")


CHECKS = tuple(name for name in vars(RobotPluginContract) if name.startswith("test_"))


def check_robot_plugin(plugin: str | type[RobotPlugin], model: RobotModel | None = None,
                       params: dict[str, Any] | None = None,
                       context_factory: Callable[[], PluginContext] | None = None,
                       advance: Callable[[RobotPlugin, PluginContext, float], None] | None = None,
                       **settings: Any) -> tuple[str, ...]:
    """Run every check of RobotPluginContract on ``plugin``; returns the names of the checks run.

    ``settings`` set the contract's other class attributes (``dt``, ``near``, ``far``, ``settle``, ...).
    Raises ContractViolation listing every check that failed, each with its rule.
    """
    attrs: dict[str, Any] = {"plugin": plugin, "model": model, "params": dict(params or {}), **settings}
    if context_factory is not None:
        attrs["context"] = lambda self: context_factory()
    if advance is not None:
        attrs["advance"] = lambda self, robot, context, dt: advance(robot, context, dt)
    contract = type("Contract", (RobotPluginContract,), attrs)
    failed = []
    for name in CHECKS:
        try:
            getattr(contract(), name)()
        except Exception as exc:   # a plugin raising where it must not is a violation too
            failed.append(f"{name}: {exc}" if isinstance(exc, ContractViolation) else
                          f"{name}: raised {type(exc).__name__}: {exc}")
    if failed:
        raise ContractViolation(f"{len(failed)} of {len(CHECKS)} contract checks failed:\n  " + "\n  ".join(failed))
    return CHECKS
