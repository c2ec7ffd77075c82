"""Navigation on the inflated static grid: free space, A* paths (8-connected) and geodesic distance fields.

Robots, the waypoint manager and the planners all ask the same questions of the static map: can a
robot of this radius stand here, what is a short collision-free path, how far is every cell by
path. The inflated grid answers them; the search kernels are compiled with numba.

Cells lie in the world as live_bt.maps.grid_frame.GridFrame says (row <-> y, col <-> x); the grid
origin is taken as axis aligned (yaw 0).
"""

from __future__ import annotations

import math

import numba as nb
import numpy as np
from scipy import ndimage

from .grid_frame import GridFrame, OnGridFrame

_SQRT2 = math.sqrt(2.0)
# 8-connected moves (dr, dc) and their lengths in cells
_DR = np.array([-1, -1, -1, 0, 0, 1, 1, 1], dtype=np.int64)
_DC = np.array([-1, 0, 1, -1, 1, -1, 0, 1], dtype=np.int64)
_COST = np.array([_SQRT2, 1.0, _SQRT2, 1.0, 1.0, _SQRT2, 1.0, _SQRT2])


class NavGrid(OnGridFrame):
    """Free space of an OccupancyGrid for a round robot: cells farther than ``inflation`` from any obstacle.

    Unknown cells (-1) count as obstacles. ``free`` is (H, W) bool; ``clearance`` (H, W) the distance
    in metres from each cell centre to the nearest obstacle cell's edge (inf if there is none).

    Optional soft inflation (like move_base's inflation cost): a free cell whose clearance exceeds
    ``inflation`` by less than ``soft_margin`` costs up to ``1 + soft_weight`` times its length, falling
    linearly to 1 at the margin, so paths keep off walls where there is room and centre in doorways.
    Smoothing then only shortcuts through cells with at least half that margin. Both default to 0
    (plain shortest paths on the hard inflated grid).
    """

    def __init__(self, grid, inflation: float, soft_margin: float = 0.0, soft_weight: float = 0.0):
        if inflation < 0:
            raise ValueError(f"inflation must be >= 0, got {inflation}")
        if soft_margin < 0 or soft_weight < 0:
            raise ValueError(f"soft_margin and soft_weight must be >= 0, got {soft_margin}, {soft_weight}")
        data = np.asarray(grid.data)
        if data.ndim != 2:
            raise ValueError(f"grid data must be 2-D, got shape {data.shape}")
        if abs(float(getattr(grid.origin, "yaw", 0.0))) > 1e-9:
            raise ValueError("NavGrid needs an axis-aligned grid (origin yaw 0)")
        self.grid = grid
        self.inflation = float(inflation)
        self.resolution = float(grid.resolution)
        origin = grid.origin
        self.origin_xy = (float(origin.x), float(origin.y))
        blocked = data != 0
        self.height, self.width = data.shape
        self.frame = GridFrame(self.origin_xy, self.resolution, data.shape)
        if blocked.any():
            edt = ndimage.distance_transform_edt(~blocked)
            self.clearance = edt * self.resolution - 0.5 * self.resolution
        else:
            self.clearance = np.full(data.shape, np.inf)
        self.clearance[blocked] = 0.0
        self.free = (~blocked) & (self.clearance >= self.inflation)
        self._free_u8 = np.ascontiguousarray(self.free, dtype=np.uint8)
        self.soft_margin, self.soft_weight = float(soft_margin), float(soft_weight)
        if self.soft_margin > 0 and self.soft_weight > 0:
            excess = np.clip((self.clearance - self.inflation) / self.soft_margin, 0.0, 1.0)
            self.cost = np.ascontiguousarray(1.0 + self.soft_weight * (1.0 - excess))
            self._smooth_u8 = np.ascontiguousarray(
                self.free & (self.clearance >= self.inflation + 0.5 * self.soft_margin), dtype=np.uint8)
            self._cost_arg = self.cost
        else:
            self.cost = np.ones(data.shape)
            self._smooth_u8 = self._free_u8
            self._cost_arg = np.ones((1, 1))
        # connected components of free space (8-connected) answer "unreachable" without a search
        self._labels, self.n_components = ndimage.label(self.free, structure=np.ones((3, 3), dtype=int))
        if self.free.any():
            _, idx = ndimage.distance_transform_edt(~self.free, return_indices=True)
            self._nearest_r, self._nearest_c = idx[0], idx[1]
        else:
            self._nearest_r = self._nearest_c = None

    # ----- coordinates -----
    def is_free(self, xy):
        """True where a robot centred at the point is clear of the inflated map; a bool for one point."""
        scalar = np.asarray(xy).ndim == 1
        rows, cols = self.world_to_cell(xy)
        ok = self.in_bounds(rows, cols)
        out = np.zeros(len(rows), dtype=bool)
        out[ok] = self.free[rows[ok], cols[ok]]
        return bool(out[0]) if scalar else out

    def nearest_free_cell(self, xy) -> tuple[int, int] | None:
        """The free cell nearest to a point (the point's own cell if free), or None if nothing is free."""
        if self._nearest_r is None:
            return None
        r, c = self.world_to_cell(xy)
        r = int(np.clip(r[0], 0, self.height - 1))
        c = int(np.clip(c[0], 0, self.width - 1))
        return int(self._nearest_r[r, c]), int(self._nearest_c[r, c])

    def reachable(self, a_xy, b_xy) -> bool:
        """Whether the free cells nearest to a and b are connected."""
        a, b = self.nearest_free_cell(a_xy), self.nearest_free_cell(b_xy)
        return a is not None and b is not None and self._labels[a] == self._labels[b]

    # ----- searches -----
    def plan(self, start_xy, goal_xy, smooth: bool = True) -> np.ndarray | None:
        """A* path (K, 2) in metres from ``start_xy`` to ``goal_xy``, or None when no path exists.

        Start and goal are snapped to their nearest free cells; the path begins at the start point and
        ends at the goal point if its cell is free, else at the snapped goal cell's centre. With
        ``smooth`` the 8-connected cell chain is shortened by line-of-sight string pulling on the free grid.
        """
        s, g = self.nearest_free_cell(start_xy), self.nearest_free_cell(goal_xy)
        if s is None or g is None or self._labels[s] != self._labels[g]:
            return None
        cells = _astar(self._free_u8, self._cost_arg, s[0], s[1], g[0], g[1])
        if cells.shape[0] == 0:
            return None
        if smooth and cells.shape[0] > 2:
            cells = cells[_string_pull(self._smooth_u8, cells)]
        pts = self.cell_to_world(cells[:, 0], cells[:, 1])
        start = np.asarray(start_xy, dtype=float).reshape(2)
        goal = np.asarray(goal_xy, dtype=float).reshape(2)
        if self.is_free(start):
            pts[0] = start
        else:
            pts = np.vstack([start, pts])
        if self.is_free(goal):
            if len(pts) == 1:
                pts = np.vstack([pts, goal])
            else:
                pts[-1] = goal
        return pts

    def distance_field(self, xy) -> np.ndarray:
        """(H, W) geodesic distance in metres from the point (snapped to free space); inf where unreachable.

        Plain path length: the soft inflation cost does not enter it."""
        s = self.nearest_free_cell(xy)
        if s is None:
            return np.full((self.height, self.width), np.inf)
        return _dijkstra(self._free_u8, np.ones((1, 1)), s[0], s[1]) * self.resolution

    def path_length(self, path: np.ndarray) -> float:
        """Length in metres of a polyline (K, 2)."""
        return polyline_length(path)


def polyline_length(path: np.ndarray) -> float:
    """Sum of segment lengths of a (K, 2) polyline."""
    p = np.asarray(path, dtype=float).reshape(-1, 2)
    return float(np.hypot(*np.diff(p, axis=0).T).sum()) if len(p) > 1 else 0.0


# ----- compiled kernels -----
# An indexed binary min-heap over cell ids: ``heap[:n]`` holds cells, ``pos[cell]`` its slot (-1 if out),
# ``key[cell]`` its priority; a cell is in the heap at most once (decrease-key), so memory stays O(cells).
@nb.njit(cache=True)
def _sift_up(heap, pos, key, i):
    cell = heap[i]
    k = key[cell]
    while i > 0:
        p = (i - 1) >> 1
        pc = heap[p]
        if key[pc] <= k:
            break
        heap[i] = pc
        pos[pc] = i
        i = p
    heap[i] = cell
    pos[cell] = i


@nb.njit(cache=True)
def _pop_min(heap, pos, key, n):
    """Remove and return the minimum cell; the heap shrinks to n - 1."""
    top = heap[0]
    pos[top] = -1
    n -= 1
    if n == 0:
        return top
    cell = heap[n]
    k = key[cell]
    i = 0
    while True:
        left = 2 * i + 1
        if left >= n:
            break
        m = left
        if left + 1 < n and key[heap[left + 1]] < key[heap[left]]:
            m = left + 1
        if k <= key[heap[m]]:
            break
        heap[i] = heap[m]
        pos[heap[i]] = i
        i = m
    heap[i] = cell
    pos[cell] = i
    return top


@nb.njit(cache=True)
def _move_ok(free, r, c, k, H, W):
    """Neighbour k of (r, c) is free and, for a diagonal, neither side cell is blocked (no corner cutting)."""
    nr, nc = r + _DR[k], c + _DC[k]
    if nr < 0 or nr >= H or nc < 0 or nc >= W or free[nr, nc] == 0:
        return False
    if _DR[k] != 0 and _DC[k] != 0:
        if free[r, nc] == 0 or free[nr, c] == 0:
            return False
    return True


@nb.njit(cache=True)
def _search(free, cost, sr, sc, gr, gc, use_goal):
    """8-connected best-first search from (sr, sc): A* to (gr, gc) with the octile heuristic when
    ``use_goal``, else Dijkstra over every reachable cell. A move costs its length times the mean
    ``cost`` of its two cells (a one-element ``cost`` means 1 everywhere); every cost is >= 1, so the
    heuristic stays admissible. Returns (g cost in cells, parent, reached goal)."""
    uniform = cost.size == 1
    H, W = free.shape
    n_cells = H * W
    g = np.full(n_cells, np.inf)
    f = np.full(n_cells, np.inf)
    parent = np.full(n_cells, -1, dtype=np.int64)
    closed = np.zeros(n_cells, dtype=np.uint8)
    heap = np.empty(n_cells, dtype=np.int64)
    pos = np.full(n_cells, -1, dtype=np.int64)
    s, goal = sr * W + sc, gr * W + gc
    g[s] = 0.0
    f[s] = 0.0
    heap[0] = s
    pos[s] = 0
    n = 1
    found = False
    while n > 0:
        u = _pop_min(heap, pos, f, n)
        n -= 1
        closed[u] = 1
        if use_goal and u == goal:
            found = True
            break
        r, c = u // W, u % W
        for k in range(8):
            if not _move_ok(free, r, c, k, H, W):
                continue
            v = (r + _DR[k]) * W + (c + _DC[k])
            if closed[v]:
                continue
            if uniform:
                nd = g[u] + _COST[k]
            else:
                nd = g[u] + _COST[k] * 0.5 * (cost[r, c] + cost[r + _DR[k], c + _DC[k]])
            if nd < g[v]:
                g[v] = nd
                parent[v] = u
                h = 0.0
                if use_goal:
                    dr = abs(r + _DR[k] - gr)
                    dc = abs(c + _DC[k] - gc)
                    h = ((dr + dc) + (_SQRT2 - 2.0) * min(dr, dc)) * (1.0 + 1e-9)
                f[v] = nd + h
                if pos[v] < 0:
                    heap[n] = v
                    n += 1
                    _sift_up(heap, pos, f, n - 1)
                else:
                    _sift_up(heap, pos, f, pos[v])
    return g, parent, found


@nb.njit(cache=True)
def _astar(free, cost, sr, sc, gr, gc):
    """Cells (K, 2) of a cheapest 8-connected path from start to goal, empty if there is none."""
    W = free.shape[1]
    _, parent, found = _search(free, cost, sr, sc, gr, gc, True)
    if not found:
        return np.empty((0, 2), dtype=np.int64)
    s, goal = sr * W + sc, gr * W + gc
    count = 1
    u = goal
    while u != s:
        u = parent[u]
        count += 1
    out = np.empty((count, 2), dtype=np.int64)
    u = goal
    for i in range(count - 1, -1, -1):
        out[i, 0] = u // W
        out[i, 1] = u % W
        u = parent[u]
    return out


@nb.njit(cache=True)
def _dijkstra(free, cost, sr, sc):
    """(H, W) 8-connected path cost in cells from (sr, sc); inf where unreachable."""
    g, _, _ = _search(free, cost, sr, sc, 0, 0, False)
    return g.reshape(free.shape)


@nb.njit(cache=True)
def _line_free(free, r0, c0, r1, c1):
    """Whether the straight line between two cell centres crosses only free cells (Amanatides-Woo walk).

    Where the line passes exactly through a cell corner both side cells must be free.
    """
    x0, y0 = c0 + 0.5, r0 + 0.5
    dx, dy = float(c1 - c0), float(r1 - r0)
    c, r = c0, r0
    step_c = 1 if dx > 0 else -1
    step_r = 1 if dy > 0 else -1
    t_dc = abs(1.0 / dx) if dx != 0 else np.inf
    t_dr = abs(1.0 / dy) if dy != 0 else np.inf
    t_c = ((c + (1 if dx > 0 else 0)) - x0) / dx if dx != 0 else np.inf
    t_r = ((r + (1 if dy > 0 else 0)) - y0) / dy if dy != 0 else np.inf
    while True:
        if free[r, c] == 0:
            return False
        if r == r1 and c == c1:
            return True
        if abs(t_c - t_r) < 1e-12:
            if free[r, c + step_c] == 0 or free[r + step_r, c] == 0:
                return False
            c += step_c
            r += step_r
            t_c += t_dc
            t_r += t_dr
        elif t_c < t_r:
            c += step_c
            t_c += t_dc
        else:
            r += step_r
            t_r += t_dr


@nb.njit(cache=True)
def _string_pull(free, cells):
    """Indices of the cells kept when each anchor jumps to the farthest cell it sees in a straight line."""
    k = cells.shape[0]
    keep = np.empty(k, dtype=np.int64)
    keep[0] = 0
    m = 1
    anchor = 0
    j = 1
    while j < k:
        if j + 1 < k and _line_free(free, cells[anchor, 0], cells[anchor, 1], cells[j + 1, 0], cells[j + 1, 1]):
            j += 1
            continue
        keep[m] = j
        m += 1
        anchor = j
        j += 1
    return keep[:m]
