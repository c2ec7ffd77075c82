"""Entry point ``sim`` of the ``live_bt.robots`` group: build a simulated robot inside the run's shared SimWorld.

    create(name, model, params, context) -> SimRobot

The first sim robot of a run builds the SimWorld from ``context.world``, ``context.clock`` (a SimClock)
and ``context.seed`` and stores it in ``context.shared['sim_world']``; later ones join it. ``params``
holds sim-only settings (see config.py): ``start: [x, y, yaw]`` (else the world's initial condition
``initial_condition`` -- default ``context.options['initial_condition']``, else 0 -- for this robot's
name), faults (``freeze_at``, ``fall_hazard_per_m``, ``estop_on_contact``), error models (``drift``,
``detector``), navigation (``follower``, ``carrot``, ``safety``, ``nav``) and the world-level ``dt``,
``active_targets`` (default ``context.options['targets']``, else the world's first target set) /
``target_set`` and ``people``. ``check_params(model, params)`` validates without building anything.
"""

from __future__ import annotations

from typing import Any

from live_bt.geometry import Pose2D
from live_bt.robot import PluginContext, RobotModel

from .config import SimRobotParams, merge_world_params, parse_world_params, split_params
from .models import default_model
from .sim_robot import SimRobot
from .sim_world import SimWorld

SHARED_KEY = "sim_world"


def get_world(context: PluginContext, world_params: dict[str, Any] | None = None) -> SimWorld:
    """The run's SimWorld (built on first use from the context)."""
    sim = context.shared.get(SHARED_KEY)
    if sim is None:
        if context.world is None:
            raise ValueError("the sim plugin needs a world (context.world is None)")
        sim = SimWorld(context.world, context.clock, context.seed, parse_world_params(world_params or {}))
        context.shared[SHARED_KEY] = sim
    elif world_params:
        merge_world_params(sim.params, world_params)
    return sim


def _start_pose(name: str, start: Pose2D | None, ic: int, world) -> Pose2D:
    if start is not None:
        return start
    ics = list(getattr(world, "initial_conditions", []) or [])
    if not ics:
        raise ValueError(f"sim robot '{name}': no 'start' given and the world has no initial conditions")
    if not 0 <= ic < len(ics):
        raise ValueError(f"sim parameter 'initial_condition' = {ic}: the world has {len(ics)}")
    if name not in ics[ic]:
        raise KeyError(f"sim robot '{name}': no 'start' given and initial condition {ic} has no pose for it "
                       f"(roles: {sorted(ics[ic])})")
    return ics[ic][name]


def check_params(model: RobotModel | None, params: dict[str, Any] | None) -> SimRobotParams:
    """Validate a sim robot's params (KeyError naming unknown keys, ValueError naming bad values)."""
    model = model or default_model("hsr")
    robot_params, world_params = split_params(params, model.kind)
    parse_world_params(world_params)
    return robot_params


def create(name: str, model: RobotModel | None, params: dict[str, Any] | None, context: PluginContext) -> SimRobot:
    """Build the sim robot ``name`` (see the module docstring)."""
    model = model or default_model("hsr")
    params = dict(params or {})
    options = context.options or {}
    if "initial_condition" not in params and options.get("initial_condition") is not None:
        params["initial_condition"] = options["initial_condition"]
    if "active_targets" not in params and "target_set" not in params and options.get("targets") is not None:
        params["active_targets"] = list(options["targets"])
    robot_params, world_params = split_params(params, model.kind)
    sim = get_world(context, world_params)
    start = _start_pose(name, robot_params.start, robot_params.initial_condition, context.world)
    return SimRobot(name, model, robot_params, sim, start)
