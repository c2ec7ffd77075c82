"""What a team plan actually covers: its sensor footprints, with line of sight, at every waypoint (at the
waypoint's heading) and along the path between them (every ``SWEEP_STEP`` m, facing the direction of
travel), as the robots see while they follow the plan."""

from __future__ import annotations

import math
import time

import numpy as np

from ..geometry import Pose2D
from .problem import Problem
from .team import RobotPlan, TeamPlan
from .viewpoints import footprints, fov_of

SWEEP_STEP = 0.5  # m between poses sampled along a path


def sweep_poses(path: np.ndarray, step: float = SWEEP_STEP) -> list[Pose2D]:
    """Poses every ``step`` m along a polyline (and at its end), facing along the segment they lie on."""
    out: list[Pose2D] = []
    path = np.asarray(path, dtype=float).reshape(-1, 2)
    carry = 0.0
    for a, b in zip(path[:-1], path[1:]):
        d = b - a
        length = float(np.hypot(d[0], d[1]))
        if length < 1e-9:
            continue
        yaw = math.atan2(d[1], d[0])
        t = carry
        while t < length:
            p = a + d * (t / length)
            out.append(Pose2D(float(p[0]), float(p[1]), yaw))
            t += step
        carry = t - length
        last = (b, yaw)
    if len(out):
        out.append(Pose2D(float(last[0][0]), float(last[0][1]), last[1]))
    return out


def covered_mask(prob: Problem, plans: dict[str, RobotPlan], kind: str, sweep: bool = True) -> np.ndarray:
    """(H, W) bool: cells inside a ``kind`` ('lidar' or 'camera') FoV, in line of sight, at some waypoint
    or (``sweep``) at some pose along the path."""
    out = np.zeros(prob.pg.shape[0] * prob.pg.shape[1], dtype=bool)
    robots = {r.name: r for r in prob.team}
    for name, plan in plans.items():
        poses = list(plan.waypoints) + (sweep_poses(plan.path) if sweep else [])
        for cells in footprints(prob.pg, [fov_of(kind, pose, robots[name]) for pose in poses]):
            out[cells] = True
    return out.reshape(prob.pg.shape)


def team_plan(prob: Problem, plans: dict[str, RobotPlan], kind: str, setting: str, t0: float,
              notes: list[str] | None = None) -> TeamPlan:
    """Summarise plans: makespan, total length, coverage of the target cells, what stays unreachable."""
    covered = covered_mask(prob, plans, kind)
    n_target = int(prob.target.sum())
    hit = covered & prob.target
    coverage = float(hit.sum() / n_target) if n_target else 1.0
    at_wps = covered_mask(prob, plans, kind, sweep=False) & prob.target
    wp_coverage = float(at_wps.sum() / n_target) if n_target else 1.0
    miss = prob.target & ~covered
    pg = prob.pg
    rr, cc = np.nonzero(prob.unreachable_free)
    mr, mc = np.nonzero(miss)
    all_notes = list(prob.notes) + list(notes or [])
    if miss.any():
        all_notes.append(f"{miss.sum() * pg.resolution ** 2:.2f} m^2 of reachable free space is not covered "
                         f"by the {kind} footprint along the plan")
    makespan = max((p.duration for p in plans.values()), default=0.0)
    return TeamPlan(plans=plans, makespan=makespan, total_length=sum(p.length for p in plans.values()),
                    coverage=coverage, unreachable=pg.cell_to_world(rr, cc), setting=setting,
                    uncovered=pg.cell_to_world(mr, mc), resolution=pg.resolution,
                    plan_time=time.perf_counter() - t0, notes=all_notes, waypoint_coverage=wp_coverage)
