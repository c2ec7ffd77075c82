"""The oracle: given the true target locations, the shortest team plan whose cameras view every target.

A target is viewed from a reachable cell within camera range and in line of sight, facing it. For a few
targets the answer is exact: for each robot and each order of its targets, a layered Dijkstra
f_k(v) = min_{u in C_k} f_{k-1}(u) + d(u, v) (one run seeded with the potentials f_{k-1} on the viewing
set C_k) gives the shortest path that views them in that order; then every assignment of targets to
robots is tried. Its total length is a lower bound on any team path that sees every target (the
experiment reports path length / oracle). More targets fall back to OR-Tools with one disjunction per
target over a sample of its viewing cells (a good plan, no longer a proven bound).
"""

from __future__ import annotations

import itertools
import math
import time

import numpy as np

from ..errors import InputError
from ..geometry import Pose2D
from .los import visible_cells
from .problem import Problem, assemble_plan, build_problem, leg_tables
from .routing import RoutingOptions, solve_with_groups
from .team import RobotPlan, RobotSpec, TeamPlan

EXACT_MAX_TARGETS = 4


def oracle_plan(grid, team: list[RobotSpec], targets, seed: int = 0, *, objective: str = "total",
                resolution: float | None = None) -> TeamPlan:
    """Shortest plan (``objective`` 'total' length, or 'makespan') whose cameras view every target.

    ``targets``: (x, y) pairs, objects with ``x`` and ``y`` (TargetLocation), or a dict of them.
    ``coverage`` is the fraction of targets viewed; ``unreachable`` the targets no camera can view.
    """
    t0 = time.perf_counter()
    if objective not in ("total", "makespan"):
        raise InputError(f"unknown oracle objective {objective!r}; valid: ['total', 'makespan']", "objective")
    pts = _target_points(targets)
    prob = build_problem(grid, team, None, resolution)
    views = {r.name: [_viewing_nodes(prob, r, p) for p in pts] for r in prob.team}
    viewable = [any(len(views[r.name][t]) for r in prob.team) for t in range(len(pts))]
    todo = [t for t in range(len(pts)) if viewable[t]]
    notes = [f"target {t} at ({pts[t][0]:.2f}, {pts[t][1]:.2f}) cannot be viewed from reachable space"
             for t in range(len(pts)) if not viewable[t]]
    if len(todo) <= EXACT_MAX_TARGETS:
        plans = _exact(prob, views, todo, pts, objective)
    else:
        plans = _grouped(prob, views, todo, pts, objective, seed)
        notes.append(f"{len(todo)} targets: OR-Tools plan over sampled viewing cells (not a proven bound)")
    total = sum(p.length for p in plans.values())
    makespan = max((p.duration for p in plans.values()), default=0.0)
    bad = np.array([pts[t] for t in range(len(pts)) if not viewable[t]], dtype=float).reshape(-1, 2)
    return TeamPlan(plans=plans, makespan=makespan, total_length=total,
                    coverage=len(todo) / len(pts) if pts else 1.0, unreachable=bad, setting="oracle",
                    resolution=prob.pg.resolution, plan_time=time.perf_counter() - t0, notes=prob.notes + notes)


def _target_points(targets) -> list[tuple[float, float]]:
    if isinstance(targets, dict):
        targets = list(targets.values())
    out = []
    for t in targets:
        x, y = (t.x, t.y) if hasattr(t, "x") else (t[0], t[1])
        if not (math.isfinite(x) and math.isfinite(y)):
            raise InputError(f"target position ({x}, {y}) is not finite", "targets")
        out.append((float(x), float(y)))
    return out


def _viewing_nodes(prob: Problem, robot: RobotSpec, p: tuple[float, float]) -> np.ndarray:
    """Graph nodes of ``robot`` within camera range of point ``p`` and in line of sight of it."""
    pg = prob.pg
    g = prob.graph_of(robot)
    sensor = np.array([[(p[1] - pg.origin[1]) / pg.resolution, (p[0] - pg.origin[0]) / pg.resolution]])
    (r,), (c,) = pg.world_to_cell([p])
    if not pg.in_bounds(r, c):
        return np.zeros(0, np.int64)
    if pg.blocked[r, c]:  # a target touching furniture: look from the nearest free cell beside it
        rr, cc = np.nonzero(~pg.blocked[max(0, r - 3):r + 4, max(0, c - 3):c + 4])
        if len(rr) == 0:
            return np.zeros(0, np.int64)
        k = int(np.argmin((rr + max(0, r - 3) - r) ** 2 + (cc + max(0, c - 3) - c) ** 2))
        sensor = np.array([[rr[k] + max(0, r - 3) + 0.5, cc[k] + max(0, c - 3) + 0.5]])
    reach_cells = max(0.0, robot.camera.max_range - pg.resolution) / pg.resolution
    vis = visible_cells(pg.blocked, sensor, reach_cells)[0]
    nodes = g.node_of.ravel()[vis]
    nodes = nodes[nodes >= 0]
    labels = g.components()
    return nodes[labels[nodes] == labels[prob.start_node[robot.name]]]


class _Layers:
    """Memoised layered Dijkstra fields for one robot: prefix of targets -> (field, tree, entry nodes)."""

    def __init__(self, prob: Problem, robot: RobotSpec, views: list[np.ndarray]):
        self.g = prob.graph_of(robot)
        self.views = views
        start = prob.start_node[robot.name]
        f, tree = self.g.distances_from_potential([start], [0.0])
        self.cache = {(): (f, tree)}

    def field(self, prefix: tuple[int, ...]):
        if prefix not in self.cache:
            f_prev, _ = self.field(prefix[:-1])
            nodes = self.views[prefix[-1]]
            self.cache[prefix] = self.g.distances_from_potential(nodes, f_prev[nodes])
        return self.cache[prefix]

    def cost(self, seq: tuple[int, ...]) -> float:
        """Length of the shortest path from the start viewing ``seq`` in order."""
        if not seq:
            return 0.0
        f_prev, _ = self.field(seq[:-1])
        nodes = self.views[seq[-1]]
        return float(f_prev[nodes].min()) if len(nodes) else math.inf

    def path(self, seq: tuple[int, ...]) -> list[int]:
        """Graph nodes of that path, and (as the last of each leg) the viewing node of each target."""
        f_prev, _ = self.field(seq[:-1])
        nodes = self.views[seq[-1]]
        end = int(nodes[int(np.argmin(f_prev[nodes]))])
        legs, ends = [], [end]
        for k in range(len(seq) - 1, -1, -1):
            _, tree = self.field(seq[:k])
            leg = self.g.path_nodes(tree, end)
            legs.append(leg)
            end = leg[0]
            if k:
                ends.append(end)
        out = []
        for leg in reversed(legs):
            out.extend(leg if not out else leg[1:] if leg[0] == out[-1] else leg)
        return out, list(reversed(ends))


def _exact(prob: Problem, views, todo, pts, objective) -> dict[str, RobotPlan]:
    layers = {r.name: _Layers(prob, r, views[r.name]) for r in prob.team}
    best_sub: dict[tuple[str, frozenset], tuple[float, tuple]] = {}

    def best_order(name, subset):
        key = (name, subset)
        if key not in best_sub:
            best = (math.inf, ())
            for perm in itertools.permutations(sorted(subset)):
                c = layers[name].cost(perm)
                if c < best[0]:
                    best = (c, perm)
            best_sub[key] = best
        return best_sub[key]

    names = [r.name for r in prob.team]
    speeds = {r.name: r.speed for r in prob.team}
    best = (math.inf, None)
    for assign in itertools.product(range(len(names)), repeat=len(todo)):
        parts = {n: frozenset(t for t, a in zip(todo, assign) if names[a] == n) for n in names}
        costs = {n: best_order(n, parts[n]) for n in names}
        if objective == "total":
            value = sum(c for c, _ in costs.values())
        else:
            value = max(c / speeds[n] for n, (c, _) in costs.items())
        if value < best[0]:
            best = (value, costs)
    plans = {}
    robots = {r.name: r for r in prob.team}
    for n in names:
        seq = best[1][n][1] if best[1] else ()
        plans[n] = _plan_from_nodes(prob, robots[n], layers[n], seq, pts)
    return plans


def _plan_from_nodes(prob, robot, layers, seq, pts) -> RobotPlan:
    g = prob.graph_of(robot)
    start = np.array([[robot.start.x, robot.start.y]])
    if not seq:
        return RobotPlan([], start, 0.0, robot.speed)
    nodes, ends = layers.path(seq)
    pieces, waypoints = [start], []
    cursor = 0
    for t, end in zip(seq, ends):
        k = nodes.index(end, cursor)
        rc = g.smooth(np.stack(g.node_rc(nodes[cursor:k + 1]), axis=1))
        xy = prob.pg.cell_to_world(rc[:, 0], rc[:, 1])
        pieces.append(xy)
        px, py = pts[t]
        waypoints.append(Pose2D(float(xy[-1, 0]), float(xy[-1, 1]), math.atan2(py - xy[-1, 1], px - xy[-1, 0])))
        cursor = k
    path = np.concatenate(pieces)
    keep = np.ones(len(path), dtype=bool)
    keep[1:] = np.any(np.abs(np.diff(path, axis=0)) > 1e-9, axis=1)
    path = path[keep]
    length = float(np.linalg.norm(np.diff(path, axis=0), axis=1).sum())
    return RobotPlan(waypoints, path, length, robot.speed)


def _grouped(prob, views, todo, pts, objective, seed) -> dict[str, RobotPlan]:
    """Many targets: OR-Tools over up to 12 sampled viewing cells per target, one visit per target."""
    rng = np.random.default_rng(seed)
    cells, group = [], []
    for t in todo:  # viewing cells as (row, col): node ids differ between robots' graphs
        cand = sorted({(int(r), int(c)) for rb in prob.team
                       for r, c in zip(*prob.graph_of(rb).node_rc(views[rb.name][t]))})
        pick = rng.choice(len(cand), size=min(12, len(cand)), replace=False)
        for k in sorted(pick):
            cells.append(cand[k])
            group.append(t)
    cells = np.array(cells, dtype=np.int64).reshape(-1, 2)
    tables = leg_tables(prob, cells)
    names = [r.name for r in prob.team]
    start = np.stack([tables[n].start_costs for n in names])
    costs = np.stack([tables[n].costs for n in names])
    speeds = np.array([r.speed for r in prob.team])
    routes = solve_with_groups(start, costs, speeds, np.array(group), RoutingOptions(), objective)
    plans = {}
    for r, route in zip(prob.team, routes):
        heads = [math.atan2(pts[group[j]][1] - prob.pg.cell_to_world(*cells[j])[0, 1],
                            pts[group[j]][0] - prob.pg.cell_to_world(*cells[j])[0, 0]) for j in route]
        plans[r.name] = assemble_plan(prob, r, tables[r.name], route, heads)
    return plans
