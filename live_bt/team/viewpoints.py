"""Choosing an inspection region for a robot and the priority waypoint to view it from (paper II-B.3, II-C).

The nearest region is nearest by PATH on the navigation grid (geodesic distance field from the robot),
not by a straight line through walls. Its priority waypoint is the centre of a collision-free cell of the
inflated grid, ``clearance_margin`` clear of its inflation, between ``min_standoff`` and camera range from
the region (every such cell: a region at the end of a narrow slot is seen only from the few cells in line
with it), facing the region, reachable from the robot, and with an unobstructed line of sight to the
region. The candidate
preferred is the one nearest the robot by path plus a penalty for straying from the preferred standoff.
A region with no such pose is marked ``no_viewpoint`` and is not offered.

Which candidate poses are collision-free and see the region depends on the static map and the region's
position only, so a ``ViewCache`` keeps them per region position (the search server holds one for the run);
only the path lookups depend on the robot.
"""

from __future__ import annotations

import math
from collections import OrderedDict
from dataclasses import dataclass
from typing import Any

import numpy as np
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import dijkstra

from ..dataclass_mapping import dataclass_from_mapping
from ..errors import InputError
from ..geometry import Pose2D
from ..maps.grid_frame import GridFrame


@dataclass
class ViewpointParams:
    """Where to look from: preferred / min standoff (m), the share of camera range usable, the cost trade-off."""

    standoff: float = 1.5
    min_standoff: float = 0.8
    range_fraction: float = 0.9
    standoff_weight: float = 2.0   # metres of path traded for one metre off the preferred standoff
    los_margin: float = 0.1        # the line of sight stops this short of the region (it sits on a surface)
    los_width: float = 0.25        # the sight band's width (m): 0.25 m of the target in view, about 32 px at 4 m (the
                                   # difficulty rule's camera); a crack between a scanned map's lines is no window
    clearance_margin: float = 0.1  # m a viewpoint keeps beyond the grid's inflation, as robots keep a margin
                                   # beyond their footprint (and move a goal that does not, out of sight)

    def __post_init__(self) -> None:
        for key in ("standoff", "range_fraction"):
            if not getattr(self, key) > 0:
                raise InputError(f"must be > 0, got {getattr(self, key)}", key=key)
        for key in ("min_standoff", "standoff_weight", "los_margin", "los_width", "clearance_margin"):
            if not getattr(self, key) >= 0:
                raise InputError(f"must be >= 0, got {getattr(self, key)}", key=key)

    @classmethod
    def from_dict(cls, data: dict[str, Any] | None, where: str | None = None) -> ViewpointParams:
        """Build from a YAML mapping; unknown keys raise InputError naming them (and ``where``)."""
        return dataclass_from_mapping(cls, data, "viewpoint", error=InputError, where=where)


@dataclass
class RegionChoice:
    """The region picked for a robot, the pose to view it from, and the path distance to that pose."""

    region: Any
    waypoint: Pose2D
    path_distance: float


def nearest_region(regions, robot_xy, navgrid, camera, segments, params: ViewpointParams | None = None,
                   **overrides) -> RegionChoice | None:
    """The region whose priority waypoint is nearest to the robot by path, or None if none can be viewed.

    Regions flagged ``no_viewpoint`` or not open are skipped; each remaining region's viewpoint is
    searched (and its ``no_viewpoint`` flag refreshed)."""
    params = _params(params, overrides)
    robot_xy = np.asarray(robot_xy, dtype=float).reshape(2)
    field = _distance_field(navgrid, robot_xy)
    best: RegionChoice | None = None
    for region in regions:
        if str(getattr(region, "state", "open")) != "open" or getattr(region, "no_viewpoint", False):
            continue
        found = _best_viewpoint(region, navgrid, camera, segments, params, field)
        _flag(region, found is None)
        if found is None or found is _UNREACHABLE:
            continue
        if best is None or found[1] < best.path_distance:
            best = RegionChoice(region, found[0], found[1])
    return best


def priority_waypoint(region, navgrid, camera, segments, robot_xy=None, params: ViewpointParams | None = None,
                      field: np.ndarray | None = None, cache: ViewCache | None = None,
                      **overrides) -> Pose2D | None:
    """A pose to view ``region`` from (see module doc), or None; ``region.no_viewpoint`` is set when no
    collision-free pose in range has line of sight to it.

    With ``robot_xy`` the pose must also be reachable from the robot (None if none is, without flagging
    the region: another robot may reach one) and the nearest by path is preferred; without it, any
    collision-free pose in line of sight, the one nearest the preferred standoff. ``field``: the robot's
    distance field when the caller has it (``navgrid.distance_field(robot_xy)``); ``cache``: a ViewCache."""
    params = _params(params, overrides)
    if field is None and robot_xy is not None:
        field = _distance_field(navgrid, np.asarray(robot_xy, dtype=float).reshape(2))
    found = _best_viewpoint(region, navgrid, camera, segments, params, field, cache)
    _flag(region, found is None)
    return None if found is None or found is _UNREACHABLE else found[0]


class ViewCache:
    """The collision-free candidate poses in line of sight of a region, by region position and camera range.

    Valid while the navigation grid and the segments stay those of the first use (the static map of a run);
    at most ``size`` positions are kept, the least recently used dropped first."""

    def __init__(self, size: int = 2048):
        self.size = size
        self._views: OrderedDict[tuple, tuple[np.ndarray, np.ndarray, np.ndarray]] = OrderedDict()

    def __len__(self) -> int:
        return len(self._views)

    def candidates(self, target: np.ndarray, reach: float, navgrid, segments, params: ViewpointParams
                   ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        key = (float(target[0]), float(target[1]), reach, params.min_standoff, params.los_margin,
               params.los_width, params.clearance_margin)
        got = self._views.get(key)
        if got is None:
            got = _candidates(target, reach, navgrid, segments, params)
            self._views[key] = got
            if len(self._views) > self.size:
                self._views.popitem(last=False)
        else:
            self._views.move_to_end(key)
        return got


def _params(params: ViewpointParams | None, overrides: dict) -> ViewpointParams:
    params = params or ViewpointParams()
    if overrides:
        params = ViewpointParams.from_dict({**params.__dict__, **overrides})
    return params


def _flag(region, no_viewpoint: bool) -> None:
    try:
        region.no_viewpoint = no_viewpoint
    except AttributeError:
        pass


_UNREACHABLE = "unreachable"


def _best_viewpoint(region, navgrid, camera, segments, params: ViewpointParams, field: np.ndarray | None,
                    cache: ViewCache | None = None):
    """(pose, path distance) of the best candidate viewpoint; None when no pose views the region at all,
    _UNREACHABLE when some do but the robot cannot reach any of them."""
    target = np.array([float(region.x), float(region.y)])
    reach = float(camera.max_range) * params.range_fraction
    if cache is None:
        cand, rr, ok = _candidates(target, reach, navgrid, segments, params)
    else:
        cand, rr, ok = cache.candidates(target, reach, navgrid, segments, params)
    if not ok.any():
        return None  # no pose views it, whoever asks
    ok = ok.copy()
    path = np.zeros(len(cand))
    if field is not None:
        path = _field_at(navgrid, field, cand)
        ok &= np.isfinite(path)
        if not ok.any():
            return _UNREACHABLE
    cost = np.where(ok, path + params.standoff_weight * np.abs(rr - params.standoff), np.inf)
    i = int(np.argmin(cost))
    yaw = math.atan2(target[1] - cand[i, 1], target[0] - cand[i, 0])
    return Pose2D(float(cand[i, 0]), float(cand[i, 1]), yaw), float(path[i])


def _candidates(target: np.ndarray, reach: float, navgrid, segments, params: ViewpointParams
                ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Candidate poses (K, 2): the centres of the free cells from ``min_standoff`` to ``reach`` of the target;
    their distance to it (K,), and which have line of sight to it (K,)."""
    free, res, origin = _grid_geometry(navgrid)
    clearance = getattr(navgrid, "clearance", None)
    if clearance is not None and params.clearance_margin > 0:
        free = free & (clearance >= float(getattr(navgrid, "inflation", 0.0)) + params.clearance_margin)
    lo = min(params.min_standoff, reach)
    frame = GridFrame(origin, res, free.shape)
    r0, c0, _ = frame.clipped_cells(target - reach)
    r1, c1, _ = frame.clipped_cells(target + reach)
    rows, cols = np.nonzero(free[int(r0[0]):int(r1[0]) + 1, int(c0[0]):int(c1[0]) + 1])
    cand = frame.cell_to_world(rows + int(r0[0]), cols + int(c0[0])).reshape(-1, 2)
    rr = np.hypot(cand[:, 0] - target[0], cand[:, 1] - target[1])
    keep = (rr >= lo) & (rr <= reach)
    cand, rr = cand[keep], rr[keep]
    ok = np.ones(len(cand), dtype=bool)
    if len(cand):
        ok = _wide_line_of_sight(cand, target, segments, params.los_margin, params.los_width)
    return cand, rr, ok


def _wide_line_of_sight(origins: np.ndarray, target: np.ndarray, segments, margin: float, width: float
                        ) -> np.ndarray:
    """Whether a band ``width`` wide from each origin to the target is clear: its centre line and both edges."""
    ok = _line_of_sight(origins, target, segments, margin)
    v = target - origins
    normal = np.column_stack([-v[:, 1], v[:, 0]]) / np.maximum(np.hypot(v[:, 0], v[:, 1]), 1e-12)[:, None]
    for side in (-0.5, 0.5):
        if width <= 0 or not ok.any():
            break
        idx = np.flatnonzero(ok)
        shift = side * width * normal[idx]
        ok[idx] = _line_of_sight(origins[idx] + shift, target + shift, segments, margin)
    return ok


def _line_of_sight(origins: np.ndarray, target: np.ndarray, segments, margin: float) -> np.ndarray:
    """Whether the segment from each origin to ``margin`` short of its target (one (2,) or one per origin)
    crosses no map segment."""
    segs = np.asarray(getattr(segments, "segments", segments) if segments is not None else np.zeros((0, 4)),
                      dtype=float).reshape(-1, 4)
    if len(origins) == 0 or len(segs) == 0:
        return np.ones(len(origins), dtype=bool)
    v = target - origins
    length = np.hypot(v[:, 0], v[:, 1])
    end = origins + v * (np.maximum(length - margin, 0.0) / np.maximum(length, 1e-12))[:, None]
    # only segments near the bounding box of all sight lines can block
    ends = np.asarray(target, dtype=float).reshape(-1, 2)
    lo = np.minimum(origins.min(axis=0), ends.min(axis=0)) - 1e-6
    hi = np.maximum(origins.max(axis=0), ends.max(axis=0)) + 1e-6
    near = ((np.maximum(segs[:, 0], segs[:, 2]) >= lo[0]) & (np.minimum(segs[:, 0], segs[:, 2]) <= hi[0])
            & (np.maximum(segs[:, 1], segs[:, 3]) >= lo[1]) & (np.minimum(segs[:, 1], segs[:, 3]) <= hi[1]))
    segs = segs[near]
    if len(segs) == 0:
        return np.ones(len(origins), dtype=bool)
    p, r = origins[:, None, :], (end - origins)[:, None, :]
    q, s = segs[None, :, :2], (segs[:, 2:] - segs[:, :2])[None, :, :]
    den = r[..., 0] * s[..., 1] - r[..., 1] * s[..., 0]
    qp = q - p
    with np.errstate(divide="ignore", invalid="ignore"):
        t = (qp[..., 0] * s[..., 1] - qp[..., 1] * s[..., 0]) / den
        u = (qp[..., 0] * r[..., 1] - qp[..., 1] * r[..., 0]) / den
    cross = (np.abs(den) > 1e-12) & (t >= 0) & (t <= 1) & (u >= 0) & (u <= 1)
    return ~cross.any(axis=1)


# ----------------------------------------------------------------------------- grid access
def _grid_geometry(navgrid) -> tuple[np.ndarray, float, tuple[float, float]]:
    """(free mask, resolution, origin xy) of a NavGrid (or anything with ``free`` and a ``grid``)."""
    free = np.asarray(navgrid.free, dtype=bool)
    res = getattr(navgrid, "resolution", None) or navgrid.grid.resolution
    origin = getattr(navgrid, "origin_xy", None)
    if origin is None:
        o = navgrid.grid.origin
        origin = (float(o.x), float(o.y))
    return free, float(res), (float(origin[0]), float(origin[1]))


def _cells(navgrid, xy: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    free, res, origin = _grid_geometry(navgrid)
    return GridFrame(origin, res, free.shape).clipped_cells(xy)


def _is_free(navgrid, xy: np.ndarray) -> np.ndarray:
    rows, cols, ok = _cells(navgrid, xy)
    return np.asarray(navgrid.free, dtype=bool)[rows, cols] & ok


def _field_at(navgrid, field: np.ndarray, xy: np.ndarray) -> np.ndarray:
    rows, cols, ok = _cells(navgrid, xy)
    return np.where(ok, field[rows, cols], np.inf)


def _distance_field(navgrid, robot_xy: np.ndarray) -> np.ndarray:
    """Geodesic metres from the robot: NavGrid.distance_field, else a private csgraph Dijkstra."""
    if hasattr(navgrid, "distance_field"):
        return np.asarray(navgrid.distance_field(robot_xy), dtype=float)
    return _dijkstra_field(navgrid, robot_xy)


def _dijkstra_field(navgrid, robot_xy: np.ndarray) -> np.ndarray:
    """Fallback: 8-connected Dijkstra over the free mask (scipy.sparse.csgraph), from the nearest free cell."""
    free, res, _ = _grid_geometry(navgrid)
    h, w = free.shape
    out = np.full((h, w), np.inf)
    if not free.any():
        return out
    rows, cols, ok = _cells(navgrid, robot_xy)
    fr, fc = np.nonzero(free)
    k = int(np.argmin((fr - rows[0]) ** 2 + (fc - cols[0]) ** 2))
    ids = np.full((h, w), -1, dtype=np.int64)
    ids[fr, fc] = np.arange(len(fr))
    src, dst, cost = [], [], []
    for dr, dc in ((0, 1), (1, 0), (1, 1), (1, -1)):
        a = ids[0:h - dr, max(0, -dc):w - max(0, dc)]
        b = ids[dr:h, max(0, dc):w - max(0, -dc)]
        m = (a >= 0) & (b >= 0)
        src.append(a[m])
        dst.append(b[m])
        cost.append(np.full(int(m.sum()), math.hypot(dr, dc) * res))
    n = len(fr)
    graph = coo_matrix((np.concatenate(cost), (np.concatenate(src), np.concatenate(dst))), shape=(n, n)).tocsr()
    dist = dijkstra(graph, directed=False, indices=k)
    out[fr, fc] = dist
    return out
