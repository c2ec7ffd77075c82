"""Lidar CPP waypoint pruning: drop viewpoints whose footprint the sweep along the path already gives.

The set cover picks viewpoints as if the lidar only looked at them; but it looks all the way, and the
wide footprint swept along the connecting paths covers most of what a viewpoint added. Greedily, largest
detour first, a waypoint is dropped (its two legs replaced by one) when the team's swept coverage of the
target cells stays at or above a floor. Coverage is counted per cell so each trial only re-sweeps the
three legs it touches.
"""

from __future__ import annotations

import numpy as np

from .evaluate import sweep_poses
from .problem import LegTable, Problem, leg_xy
from .team import RobotSpec
from .viewpoints import footprints, fov_of


class _Sweeper:
    """Per-leg target cells seen by the lidar along it, cached, as lists of index arrays (one per pose)."""

    def __init__(self, prob: Problem, tables: dict[str, LegTable], step: float = 1.0):
        self.prob = prob
        self.step = step
        self.tables = tables
        self.robots = {r.name: r for r in prob.team}
        flat = prob.target.ravel()
        self.tindex = np.full(flat.size, -1, dtype=np.int64)
        self.tindex[np.nonzero(flat)[0]] = np.arange(int(flat.sum()))
        self.n = int(flat.sum())
        self.cache: dict[tuple[str, int, int], list[np.ndarray]] = {}

    def node(self, name: str, point: int | None) -> int:
        return self.prob.start_node[name] if point is None else int(self.tables[name].point_nodes[point])

    def leg(self, name: str, a: int | None, b: int) -> list[np.ndarray]:
        key = (name, -1 if a is None else a, b)
        if key not in self.cache:
            robot: RobotSpec = self.robots[name]
            xy = leg_xy(self.prob, robot, self.tables[name], self.node(name, a), self.node(name, b))
            if a is None:
                xy = np.concatenate([[[robot.start.x, robot.start.y]], xy])
            sets = []
            fovs = [fov_of("lidar", pose, robot) for pose in sweep_poses(xy, self.step)]
            for cells in footprints(self.prob.pg, fovs):
                cells = self.tindex[cells]
                sets.append(cells[cells >= 0])
            self.cache[key] = sets
        return self.cache[key]


    def coverage(self, routes: dict[str, list[int]]) -> float:
        """Fraction of target cells the lidar sweeps along these routes (from each robot's start)."""
        seen = np.zeros(self.n, dtype=bool)
        for name, route in routes.items():
            prev = None
            for p in route:
                for s in self.leg(name, prev, p):
                    seen[s] = True
                prev = p
        return float(seen.sum() / self.n) if self.n else 1.0


def _apply(counts: np.ndarray, sets: list[np.ndarray], sign: int) -> None:
    for s in sets:
        counts[s] += sign


def prune_lidar_routes(prob: Problem, tables: dict[str, LegTable], routes: dict[str, list[int]],
                       floor: float, reroute=None, margin: float = 0.002) -> dict[str, list[int]]:
    """Routes with redundant waypoints removed while swept lidar coverage stays >= ``floor`` + ``margin``.

    ``reroute(points) -> routes`` (optional) routes the surviving points afresh (rebalancing the team);
    its answer is taken when it still sweeps at least ``floor`` (the margin leaves room for its new legs).
    """
    sw = _Sweeper(prob, tables)
    if sw.n == 0:
        return routes
    routes = {n: list(r) for n, r in routes.items()}
    counts = np.zeros(sw.n, dtype=np.int32)
    for name, route in routes.items():
        prev = None
        for p in route:
            _apply(counts, sw.leg(name, prev, p), 1)
            prev = p
    need = int(np.ceil(min(1.0, floor + margin) * sw.n - 1e-9))

    def detour(name, k):
        """Length saved by skipping the k-th waypoint of a route."""
        route, t = routes[name], tables[name]
        prev = route[k - 1] if k else None

        def cost(a, b):
            return t.start_costs[b] if a is None else t.costs[a, b]

        if k + 1 < len(route):
            return cost(prev, route[k]) + cost(route[k], route[k + 1]) - cost(prev, route[k + 1])
        return cost(prev, route[k])

    order = sorted(((detour(n, k), n, p) for n, r in routes.items() for k, p in enumerate(r)), reverse=True)
    for _, name, p in order:
        route = routes[name]
        k = route.index(p)
        prev = route[k - 1] if k else None
        nxt = route[k + 1] if k + 1 < len(route) else None
        old = [sw.leg(name, prev, p)] + ([sw.leg(name, p, nxt)] if nxt is not None else [])
        new = [sw.leg(name, prev, nxt)] if nxt is not None else []
        for s in old:
            _apply(counts, s, -1)
        for s in new:
            _apply(counts, s, 1)
        if int((counts > 0).sum()) >= need:
            route.pop(k)
        else:
            for s in new:
                _apply(counts, s, -1)
            for s in old:
                _apply(counts, s, 1)
    if reroute is not None:
        again = reroute(sorted(p for r in routes.values() for p in r))
        if again is not None and sw.coverage(again) >= floor:
            return again
    return routes
