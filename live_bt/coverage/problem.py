"""What every planner here starts from: the planning grid, where each robot can go, and what to cover.

Robots are grouped by footprint radius (one inflated graph per radius). A start pose inside an obstacle
is an input error; a start a little too close to a wall is snapped to the nearest cell with room for the
footprint. "Reachable free cells" are the free cells some robot's body can occupy: its reachable centres
dilated by its footprint radius.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from scipy import ndimage

from ..errors import InputError
from ..geometry import Pose2D
from ..maps.grid_frame import GridFrame
from .geodesic import GeodesicGraph
from .grid import PlanningGrid, planning_grid
from .team import RobotPlan, RobotSpec, validate_team


@dataclass
class Problem:
    """Planning grid, team, one geodesic graph per footprint radius (radii with equal inflated maps share one),
    each robot's start node and reach."""

    pg: PlanningGrid
    team: list[RobotSpec]
    graphs: dict[float, GeodesicGraph]
    start_node: dict[str, int]
    reach: dict[str, np.ndarray]
    target: np.ndarray
    unreachable_free: np.ndarray
    notes: list[str] = field(default_factory=list)

    def graph_of(self, robot: RobotSpec) -> GeodesicGraph:
        return self.graphs[_key(robot.footprint_radius)]

    def reachable_any(self) -> np.ndarray:
        out = np.zeros(self.pg.shape, dtype=bool)
        for m in self.reach.values():
            out |= m
        return out

    def viewpoint_region(self, band: float = 0.5, margin: float = 0.15) -> np.ndarray:
        """Where to put viewpoints: cells every robot reaches, plus cells only some reach that lie more than
        ``band`` m from those (a room only the small robot fits in, a robot shut in alone), but not the thin
        strip along walls that only the slimmest robot fits, which would load all the work on it. Within
        that, cells with ``margin`` m of clearance to spare for the widest robot, except in places too
        narrow to have any (a stop grazing a wall is where drift turns into a bump)."""
        pg = self.pg
        union = self.reachable_any()
        common = np.ones(pg.shape, dtype=bool)
        for m in self.reach.values():
            common &= m
        if common.any():
            near = ndimage.distance_transform_edt(~common) * pg.resolution <= band
            region = common | (union & ~near)
        else:
            region = union
        widest = max(r.footprint_radius for r in self.team)
        roomy = region & pg.inflated_free(widest + margin)
        if not roomy.any():
            return region
        near_roomy = ndimage.distance_transform_edt(~roomy) * pg.resolution <= band
        return roomy | (region & ~near_roomy)


def _key(radius: float) -> float:
    return round(float(radius), 4)


def build_problem(grid, team, observed=None, resolution: float | None = None, snap_start: float = 0.0) -> Problem:
    """Validate the team against the map and work out reach and the cells left to cover.

    ``snap_start`` (m): how far a start pose inside an obstacle may be moved to free space (0: refuse it,
    as for a user's input; replanning from estimated poses, which drift into walls, allows some).
    """
    team = validate_team(team)
    pg = planning_grid(grid, resolution)
    fine = np.asarray(grid.data)
    graphs: dict[float, GeodesicGraph] = {}
    for r in team:
        k = _key(r.footprint_radius)
        if k not in graphs:
            mask = pg.inflated_free(r.footprint_radius)
            same = [g for g in graphs.values() if np.array_equal(g.mask, mask)]  # radii a cell apart or less
            graphs[k] = same[0] if same else GeodesicGraph(mask, pg.resolution)
    start_node, reach = {}, {}
    body = np.zeros(pg.shape, dtype=bool)
    notes = []
    for r in team:
        g = graphs[_key(r.footprint_radius)]
        node = _start_node(grid, fine, pg, g, r, snap_start, notes)
        start_node[r.name] = node
        labels = g.components()
        comp = labels == labels[node]
        m = np.zeros(pg.shape, dtype=bool)
        m[g.rows[comp], g.cols[comp]] = True
        reach[r.name] = m
        dist = ndimage.distance_transform_edt(~m) * pg.resolution
        body |= dist <= r.footprint_radius + 0.75 * pg.resolution
    left = pg.free.copy()
    if observed is not None:
        left &= ~pg.pool_mask(observed)
    target = left & body
    unreachable = left & ~body
    area = unreachable.sum() * pg.resolution ** 2
    if area >= 0.01:
        notes.append(f"{area:.2f} m^2 of free space no robot can reach")
    return Problem(pg, team, graphs, start_node, reach, target, unreachable, notes)


def _start_node(grid, fine: np.ndarray, pg: PlanningGrid, g: GeodesicGraph, robot: RobotSpec,
                snap: float = 0.0, notes: list[str] | None = None) -> int:
    where = f"team[{robot.name!r}]"
    x, y = robot.start.x, robot.start.y
    fine_rows, fine_cols = GridFrame(pg.origin, float(grid.resolution), fine.shape).world_to_cell(np.array([x, y]))
    fr, fc = int(fine_rows), int(fine_cols)
    if not (0 <= fr < fine.shape[0] and 0 <= fc < fine.shape[1]):
        raise InputError(f"start pose ({x:.2f}, {y:.2f}) is outside the map", where, "start")
    if (fine[fr, fc] >= 50 or fine[fr, fc] < 0) and snap <= 0:
        what = "inside an obstacle" if fine[fr, fc] >= 50 else "in unknown space"
        raise InputError(f"start pose ({x:.2f}, {y:.2f}) is {what}", where, "start")
    (r,), (c,) = pg.world_to_cell([(x, y)])
    if g.node_of[r, c] >= 0:
        return int(g.node_of[r, c])
    if fine[fr, fc] >= 50 or fine[fr, fc] < 0:
        if notes is not None:
            notes.append(f"start of {robot.name} at ({x:.2f}, {y:.2f}) is in an obstacle: moved to free space")
    reach_cells = int(math.ceil((robot.footprint_radius + 0.3 + snap) / pg.resolution)) + 1
    r0, r1 = max(0, r - reach_cells), min(pg.shape[0], r + reach_cells + 1)
    c0, c1 = max(0, c - reach_cells), min(pg.shape[1], c + reach_cells + 1)
    win = g.node_of[r0:r1, c0:c1]
    rr, cc = np.nonzero(win >= 0)
    if len(rr) == 0:
        raise InputError(f"start pose ({x:.2f}, {y:.2f}) has no room for a footprint of radius "
                         f"{robot.footprint_radius} m (too close to obstacles)", where, "start")
    d = (rr + r0 - r) ** 2 + (cc + c0 - c) ** 2
    k = int(np.argmin(d))
    return int(win[rr[k], cc[k]])


@dataclass
class LegTable:
    """Geodesic distances and trees between a set of route points for one robot."""

    start_costs: np.ndarray  # (N,)
    costs: np.ndarray        # (N, N)
    point_nodes: np.ndarray  # (N,) graph node of each point, -1 if the robot cannot stand there
    trees: dict[int, np.ndarray]  # source node -> predecessor tree (GeodesicGraph.tree_path)


def leg_tables(prob: Problem, point_cells: np.ndarray) -> dict[str, LegTable]:
    """Distances start -> points and points -> points for every robot (inf where unreachable)."""
    point_cells = np.asarray(point_cells, dtype=np.int64).reshape(-1, 2)
    out: dict[str, LegTable] = {}
    by_graph: dict[int, list[RobotSpec]] = {}   # radii whose inflated maps are equal share one graph
    for r in prob.team:
        by_graph.setdefault(id(prob.graph_of(r)), []).append(r)
    n = len(point_cells)
    for robots in by_graph.values():
        g = prob.graph_of(robots[0])
        nodes = g.nodes_at(point_cells[:, 0], point_cells[:, 1]) if n else np.zeros(0, np.int64)
        sources = sorted({int(v) for v in nodes if v >= 0} | {prob.start_node[r.name] for r in robots})
        safe = np.where(nodes >= 0, nodes, 0)
        dist, pred = g.distances(sources, safe)
        row_of = {s: i for i, s in enumerate(sources)}
        trees = {s: pred[i] for i, s in enumerate(sources)}
        costs = np.full((n, n), np.inf)
        for i in range(n):
            if nodes[i] >= 0:
                costs[i] = np.where(nodes >= 0, dist[row_of[int(nodes[i])]], np.inf)
        for r in robots:
            s = dist[row_of[prob.start_node[r.name]]] if n else np.zeros(0)
            out[r.name] = LegTable(np.where(nodes >= 0, s, np.inf), costs, nodes, trees)
    return out


def assemble_plan(prob: Problem, robot: RobotSpec, table: LegTable, route: list[int],
                  headings: list[float | None]) -> RobotPlan:
    """Turn a route (point indices) into waypoints plus the concatenated smoothed geodesic path.

    A heading of None means "direction of travel": the direction of the path arriving at the waypoint.
    """
    start_xy = np.array([robot.start.x, robot.start.y])
    pieces = [start_xy[None, :]]
    cur = prob.start_node[robot.name]
    waypoints: list[Pose2D] = []
    last_yaw = robot.start.yaw
    for p, yaw in zip(route, headings):
        node = int(table.point_nodes[p])
        xy = leg_xy(prob, robot, table, cur, node)
        pieces.append(xy)
        travel = _arrival_direction(np.concatenate(pieces[-2:]))
        if travel is not None:
            last_yaw = travel
        wyaw = last_yaw if yaw is None else float(yaw)
        waypoints.append(Pose2D(float(xy[-1, 0]), float(xy[-1, 1]), wyaw))
        cur = node
    path = np.concatenate(pieces)
    keep = np.ones(len(path), dtype=bool)
    keep[1:] = np.any(np.abs(np.diff(path, axis=0)) > 1e-9, axis=1)
    path = path[keep]
    length = float(np.linalg.norm(np.diff(path, axis=0), axis=1).sum()) if len(path) > 1 else 0.0
    return RobotPlan(waypoints, path, length, robot.speed)


def leg_xy(prob: Problem, robot: RobotSpec, table: LegTable, from_node: int, to_node: int) -> np.ndarray:
    """World points (K, 2) of the smoothed geodesic leg between two graph nodes (``from_node`` a tree root)."""
    g = prob.graph_of(robot)
    if from_node == to_node:
        rc = np.stack(g.node_rc([from_node]), axis=1)
    else:
        rc = g.smooth(g.tree_path(table.trees[from_node], to_node))
    return prob.pg.cell_to_world(rc[:, 0], rc[:, 1])


def _arrival_direction(xy: np.ndarray) -> float | None:
    """Heading of the last non-degenerate step of a polyline (None if it does not move)."""
    d = np.diff(xy, axis=0)
    moving = np.nonzero(np.hypot(d[:, 0], d[:, 1]) > 1e-6)[0]
    if len(moving) == 0:
        return None
    dx, dy = d[moving[-1]]
    return math.atan2(dy, dx)
