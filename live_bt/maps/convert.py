"""Conversions between vector maps and occupancy grids: rasterize walls, and extract walls from a grid.

``rasterize`` marks every cell a segment passes through (exact grid traversal, so a wall is
4-connected and grid searches cannot slip diagonally through it); ``extract_segments`` turns the
occupied cells of a grid (e.g. a ROS map) back into line segments so analytic ray casting works on it.
"""

from __future__ import annotations

import math

import numpy as np

from ..geometry import Pose2D
from .occupancy import FREE, OCCUPIED, OccupancyGrid
from .vectormap import VectorMap

_EPS = 1e-9


def _as_segments(vmap) -> np.ndarray:
    seg = vmap.segments if isinstance(vmap, VectorMap) else vmap
    seg = np.asarray(seg, dtype=float)
    if seg.size == 0:
        return np.zeros((0, 4))
    if seg.ndim != 2 or seg.shape[1] != 4:
        raise ValueError(f"segments must be (N, 4) rows x1, y1, x2, y2, got shape {seg.shape}")
    return seg


def _crossings(a: np.ndarray, d: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Segment ids and parameters t in (0, 1) where segments a + t d cross integer grid lines of one axis."""
    moving = np.abs(d) > _EPS
    lo, hi = np.minimum(a, a + d), np.maximum(a, a + d)
    first = np.floor(lo) + 1
    count = np.where(moving, np.maximum(np.ceil(hi) - first, 0), 0).astype(np.int64)
    ids = np.repeat(np.arange(len(a)), count)
    offset = np.arange(count.sum()) - np.repeat(np.cumsum(count) - count, count)
    t = (first[ids] + offset - a[ids]) / d[ids]
    return ids, t


def _traversal_cells(p0: np.ndarray, p1: np.ndarray) -> np.ndarray:
    """(K, 2) integer (col, row) of every unit cell that segments p0 -> p1 (N, 2, in cell units) pass through.

    Each segment is broken at every grid-line crossing and the cell of each piece's midpoint is taken (with
    both endpoints' cells). Where a segment crosses exactly through a cell corner, the cell one step along x
    is added so the chain of cells stays 4-connected.
    """
    d = p1 - p0
    n = len(p0)
    ix, tx = _crossings(p0[:, 0], d[:, 0])
    iy, ty = _crossings(p0[:, 1], d[:, 1])
    ids = np.concatenate([np.arange(n), np.arange(n), ix, iy])
    t = np.concatenate([np.zeros(n), np.ones(n), tx, ty])
    axis = np.concatenate([np.full(2 * n, -1), np.zeros(len(ix), dtype=np.int64), np.ones(len(iy), dtype=np.int64)])
    order = np.lexsort((t, ids))
    ids, t, axis = ids[order], t[order], axis[order]
    same = ids[1:] == ids[:-1]
    mid_ids = ids[1:][same]
    mid_t = (t[1:][same] + t[:-1][same]) / 2.0
    corner = same & (np.abs(t[1:] - t[:-1]) < 1e-7) & (axis[1:] >= 0) & (axis[:-1] >= 0) & (axis[1:] != axis[:-1])
    c_ids, c_t = ids[1:][corner], t[1:][corner]
    nudge = np.column_stack([np.copysign(1e-6, d[c_ids, 0]), -np.copysign(1e-6, d[c_ids, 1])])
    pts = np.concatenate([p0, p1, p0[mid_ids] + mid_t[:, None] * d[mid_ids],
                          p0[c_ids] + c_t[:, None] * d[c_ids] + nudge])
    return np.floor(pts).astype(np.int64)


def segment_cells(p0: np.ndarray, p1: np.ndarray) -> np.ndarray:
    """(K, 2) unique integer (col, row) of the unit cells the segment p0 -> p1 (in cell units) passes through."""
    cells = _traversal_cells(np.asarray(p0, dtype=float).reshape(1, 2), np.asarray(p1, dtype=float).reshape(1, 2))
    return np.unique(cells, axis=0)


def burn_segments(grid: OccupancyGrid, segments, value: int = OCCUPIED) -> OccupancyGrid:
    """Set every cell touched by ``segments`` (N, 4 world coords) to ``value`` in place; returns ``grid``.

    Parts of segments outside the grid are ignored.
    """
    seg = _as_segments(segments)
    if not len(seg):
        return grid
    frame = grid.frame
    cells = _traversal_cells(frame.to_cell_units(seg[:, 0:2]), frame.to_cell_units(seg[:, 2:4]))
    ok = (cells[:, 0] >= 0) & (cells[:, 0] < grid.width) & (cells[:, 1] >= 0) & (cells[:, 1] < grid.height)
    grid.data[cells[ok, 1], cells[ok, 0]] = value
    return grid


def empty_grid(bounds: tuple[float, float, float, float], resolution: float, padding: float = 0.5,
               fill: int = FREE) -> OccupancyGrid:
    """An axis-aligned grid covering ``bounds`` (xmin, ymin, xmax, ymax) plus ``padding`` on every side."""
    xmin, ymin, xmax, ymax = (float(v) for v in bounds)
    if resolution <= 0:
        raise ValueError(f"resolution must be positive, got {resolution}")
    w = max(1, math.ceil((xmax - xmin + 2 * padding) / resolution - 1e-9))
    h = max(1, math.ceil((ymax - ymin + 2 * padding) / resolution - 1e-9))
    return OccupancyGrid(np.full((h, w), fill, dtype=np.int8), resolution, Pose2D(xmin - padding, ymin - padding, 0.0))


def rasterize(vmap, resolution: float, padding: float = 0.5, bounds=None) -> OccupancyGrid:
    """Occupancy grid of a vector map (or (N, 4) segments): wall cells 100, every other cell 0.

    The grid covers the map's bounds (or ``bounds`` = (xmin, ymin, xmax, ymax)) plus ``padding`` metres.
    """
    seg = _as_segments(vmap)
    if bounds is None:
        if not len(seg):
            raise ValueError("cannot rasterize an empty map without bounds")
        bounds = (min(seg[:, 0].min(), seg[:, 2].min()), min(seg[:, 1].min(), seg[:, 3].min()),
                  max(seg[:, 0].max(), seg[:, 2].max()), max(seg[:, 1].max(), seg[:, 3].max()))
    grid = empty_grid(bounds, resolution, padding)
    return burn_segments(grid, seg)


# ------------------------------------------------------------------------------------------------
# occupancy grid -> segments
# ------------------------------------------------------------------------------------------------

def _boundary_loops(occ: np.ndarray) -> list[np.ndarray]:
    """Closed loops (K, 2) of cell-corner vertices (x = col, y = row) around the occupied regions.

    Every edge between an occupied cell and a non-occupied one (or the grid's outside) is directed with
    the occupied side on its left, then edges are chained end to start into loops.
    """
    h, w = occ.shape
    pad = np.zeros((h + 2, w + 2), dtype=bool)
    pad[1:-1, 1:-1] = occ
    inner = pad[1:-1, 1:-1]
    r, c = np.nonzero(inner & ~pad[:-2, 1:-1])  # free below: edge (c, r) -> (c+1, r)
    starts = [np.column_stack([c, r])]
    ends = [np.column_stack([c + 1, r])]
    r, c = np.nonzero(inner & ~pad[1:-1, 2:])  # free right: (c+1, r) -> (c+1, r+1)
    starts.append(np.column_stack([c + 1, r]))
    ends.append(np.column_stack([c + 1, r + 1]))
    r, c = np.nonzero(inner & ~pad[2:, 1:-1])  # free above: (c+1, r+1) -> (c, r+1)
    starts.append(np.column_stack([c + 1, r + 1]))
    ends.append(np.column_stack([c, r + 1]))
    r, c = np.nonzero(inner & ~pad[1:-1, :-2])  # free left: (c, r+1) -> (c, r)
    starts.append(np.column_stack([c, r + 1]))
    ends.append(np.column_stack([c, r]))
    s = np.concatenate(starts)
    e = np.concatenate(ends)
    if not len(s):
        return []
    # successor of each edge: the edge leaving its end vertex, preferring a right turn, then straight, then
    # left (at a vertex where two occupied cells touch diagonally, right turns join them into one outline)
    d = e - s
    code = _DIR_CODE[(d[:, 0] + 1) * 3 + (d[:, 1] + 1)]
    stride = w + 3
    skey = (s[:, 1] * stride + s[:, 0]) * 4 + code
    order = np.argsort(skey)
    sorted_keys = skey[order]
    ekey = (e[:, 1] * stride + e[:, 0]) * 4
    nxt = np.full(len(s), -1, dtype=np.int64)
    for turn in (_RIGHT, _STRAIGHT, _LEFT):
        want = ekey + turn[code]
        pos = np.clip(np.searchsorted(sorted_keys, want), 0, len(s) - 1)
        found = (sorted_keys[pos] == want) & (nxt < 0)
        nxt[found] = order[pos[found]]
    used = np.zeros(len(s), dtype=bool)
    nxt_l = nxt.tolist()
    loops = []
    for first in range(len(s)):
        if used[first]:
            continue
        idx = []
        cur = first
        while cur >= 0 and not used[cur]:
            used[cur] = True
            idx.append(cur)
            cur = nxt_l[cur]
        loops.append(s[idx].astype(float))
    return loops


# direction codes of unit steps (+x, +y, -x, -y), indexed by (dx + 1) * 3 + (dy + 1), and the code after a turn
_DIR_CODE = np.array([-1, 2, -1, 3, -1, 1, -1, 0, -1])
_RIGHT = np.array([3, 0, 1, 2])
_STRAIGHT = np.array([0, 1, 2, 3])
_LEFT = np.array([1, 2, 3, 0])


def _simplify(pts: np.ndarray, tol: float) -> np.ndarray:
    """Douglas-Peucker on an open polyline (K, 2): indices kept are within ``tol`` of the original."""
    keep = np.zeros(len(pts), dtype=bool)
    keep[0] = keep[-1] = True
    stack = [(0, len(pts) - 1)]
    while stack:
        i, j = stack.pop()
        if j <= i + 1:
            continue
        a, b = pts[i], pts[j]
        d = b - a
        n = np.hypot(d[0], d[1])
        rel = pts[i + 1:j] - a
        if n > 0:
            dist = np.abs(d[0] * rel[:, 1] - d[1] * rel[:, 0]) / n
        else:
            dist = np.hypot(rel[:, 0], rel[:, 1])
        k = int(np.argmax(dist))
        if dist[k] > tol:
            m = i + 1 + k
            keep[m] = True
            stack.append((i, m))
            stack.append((m, j))
    return pts[keep]


def _inset(loop: np.ndarray, inset: float) -> np.ndarray:
    """Move each vertex of an axis-aligned outline ``inset`` cells to the left of its edges (into the walls)."""
    din = loop - np.roll(loop, 1, axis=0)
    dout = np.roll(loop, -1, axis=0) - loop
    nin = np.column_stack([-din[:, 1], din[:, 0]])
    nout = np.column_stack([-dout[:, 1], dout[:, 0]])
    straight = np.all(din == dout, axis=1)
    off = np.where(straight[:, None], nin, nin + nout)
    return loop + inset * off


def extract_segments(grid: OccupancyGrid, tolerance: float = 0.5, threshold: int = 50, inset: float = 0.5,
                     name: str = ""):
    """Wall segments of a grid's occupied cells (value >= ``threshold``), in world coordinates.

    Traces the outline of every occupied region along cell edges, moves it ``inset`` cells into the
    walls (0.5: through the centres of the boundary cells, where a rasterized wall's line lies; a one-cell
    wall becomes its centre line), then simplifies it with Douglas-Peucker at ``tolerance`` cells. A ray
    cast on the segments meets the grid's walls within about one cell. Returns a VectorMap.
    """
    loops = _boundary_loops(grid.data >= threshold)
    out = []
    for loop in loops:
        if len(loop) < 3:
            continue
        loop = _inset(loop, inset)
        # split the closed loop at its first vertex and the vertex farthest from it, simplify both halves
        far = int(np.argmax(np.hypot(*(loop - loop[0]).T)))
        if far == 0:
            continue  # collapsed to a point (a lone cell with inset 0.5)
        closed = np.vstack([loop, loop[:1]])
        for part in (closed[:far + 1], closed[far:]):
            p = _simplify(part, tolerance)
            out.append(np.hstack([p[:-1], p[1:]]))
    if not out:
        return VectorMap(np.zeros((0, 4)), name)
    seg = np.concatenate(out)
    seg = seg[np.hypot(seg[:, 2] - seg[:, 0], seg[:, 3] - seg[:, 1]) > 1e-9] * grid.resolution
    world = np.hstack([grid.frame.to_world(seg[:, :2]), grid.frame.to_world(seg[:, 2:])])
    return VectorMap(world, name)
