"""What a team plan actually covers: the union of its waypoints' sensor footprints with line of sight."""

from __future__ import annotations

import numpy as np

from .problem import Problem
from .team import RobotPlan, TeamPlan
from .viewpoints import footprint_cells, fov_of


def covered_mask(prob: Problem, plans: dict[str, RobotPlan], kind: str) -> np.ndarray:
    """(H, W) bool: cells inside some waypoint's ``kind`` ('lidar' or 'camera') FoV, in line of sight."""
    out = np.zeros(prob.pg.shape[0] * prob.pg.shape[1], dtype=bool)
    robots = {r.name: r for r in prob.team}
    for name, plan in plans.items():
        for wp in plan.waypoints:
            out[footprint_cells(prob.pg, fov_of(kind, wp, robots[name]))] = True
    return out.reshape(prob.pg.shape)


def team_plan(prob: Problem, plans: dict[str, RobotPlan], kind: str, setting: str, t0: float,
              notes: list[str] | None = None) -> TeamPlan:
    """Summarise plans: makespan, total length, coverage of the target cells, what stays unreachable."""
    import time

    covered = covered_mask(prob, plans, kind)
    n_target = int(prob.target.sum())
    hit = covered & prob.target
    coverage = float(hit.sum() / n_target) if n_target else 1.0
    miss = prob.target & ~covered
    pg = prob.pg
    rr, cc = np.nonzero(prob.unreachable_free)
    mr, mc = np.nonzero(miss)
    all_notes = list(prob.notes) + list(notes or [])
    if miss.any():
        all_notes.append(f"{miss.sum() * pg.resolution ** 2:.2f} m^2 of reachable free space is not covered "
                         f"by any waypoint's {kind} footprint")
    makespan = max((p.duration for p in plans.values()), default=0.0)
    return TeamPlan(plans=plans, makespan=makespan, total_length=sum(p.length for p in plans.values()),
                    coverage=coverage, unreachable=pg.cell_to_world(rr, cc), setting=setting,
                    uncovered=pg.cell_to_world(mr, mc), resolution=pg.resolution,
                    plan_time=time.perf_counter() - t0, notes=all_notes)
