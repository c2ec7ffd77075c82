"""The Bayesian search map of the paper's section II-A: per-cell target probability and its entropy H(M_t).

Cells start at 0.5, static-map cells at 1; a cell inside a sensor FoV and in line of sight of the
sensor is observed "free" and updated with Bayes' rule under a sensor model (p_detect, p_false_alarm).
The default model p_detect = 1, p_false_alarm = 0 is the limit that gives the paper's 0 / 1 behaviour.
Separate layers remember which cells the lidar and the camera have seen (inspection filtering uses the
camera layer). Entropy (eq. 1) is kept incrementally so it costs nothing per step.

Line of sight is a polar visibility test: the static segments near the FoV are binned by the
"diamond angle" (a cheap monotonic stand-in for atan2) around the FoV origin, keeping the nearest
blocking distance per bin; a cell is seen when it lies inside the FoV polygon and no nearer than that.
Only the FoV's bounding box is touched.
"""

from __future__ import annotations

import math
from dataclasses import Field, dataclass, field
from typing import Any

import numpy as np
from numba import njit

from ..dataclass_mapping import dataclass_from_mapping
from ..errors import InputError
from ..fov import FoV
from ..maps.grid_frame import GridFrame

# number of diamond-angle bins of the visibility polygon (about 0.1 deg each: 2.5 cm at 15 m)
_N_BINS = 4096


@dataclass
class SensorModel:
    """P(observation | cell): p_detect = P(sensor reports a target | target there); p_false_alarm =
    P(sensor reports a target | nothing there). The defaults are the paper's limit: seen free -> 0."""

    p_detect: float = 1.0
    p_false_alarm: float = 0.0


@dataclass
class SearchMapParams:
    """Search-map settings: one sensor model per FoV kind, the prior, and the line-of-sight tolerance.

    ``los_tolerance`` (m) lets a cell whose centre lies just behind the first surface hit still count
    as seen (the surface itself is visible); None means half a cell diagonal. ``entropy_base``: e (nats), 2 (bits).
    """

    prior: float = 0.5
    lidar: SensorModel = field(default_factory=SensorModel)
    camera: SensorModel = field(default_factory=SensorModel)
    los_tolerance: float | None = None
    entropy_base: float = math.e

    def __post_init__(self) -> None:
        if not 0.0 < self.prior < 1.0:
            raise InputError(f"prior must be in (0, 1), got {self.prior}", key="prior")
        for name, m in (("lidar", self.lidar), ("camera", self.camera)):
            if not (0.0 <= m.p_false_alarm < m.p_detect <= 1.0):
                raise InputError(f"need 0 <= p_false_alarm < p_detect <= 1, got {m}", key=name)
        if self.entropy_base <= 1.0:
            raise InputError(f"entropy_base must be > 1, got {self.entropy_base}", key="entropy_base")

    @classmethod
    def from_dict(cls, data: dict[str, Any] | None, where: str | None = None) -> SearchMapParams:
        """Build from a YAML mapping; an unknown key raises InputError naming it (and ``where``)."""
        return dataclass_from_mapping(cls, data, "search map", error=InputError, where=where,
                                      nested={"lidar": SensorModel, "camera": SensorModel}, convert=_probability)


def _probability(key: str, value: Any, f: Field) -> Any:
    """Sensor-model probabilities are floats (YAML may write 1 or 0)."""
    return float(value) if f.name in ("p_detect", "p_false_alarm") else value


class SearchMap:
    """Team search map over a static occupancy grid (``data`` int8, ``resolution``, ``origin``).

    ``los_segments`` (N, 4) are the default line-of-sight blockers (usually the static vector map).
    """

    def __init__(self, static: Any, params: SearchMapParams | None = None, los_segments: Any = None):
        self.params = params or SearchMapParams()
        data = np.asarray(static.data)
        if data.ndim != 2:
            raise InputError(f"static grid must be 2-D, got shape {data.shape}", key="data")
        self.resolution = float(static.resolution)
        if abs(float(getattr(static.origin, "yaw", 0.0))) > 1e-9:
            raise InputError("a rotated grid origin is not supported (yaw must be 0)", key="origin")
        self.origin = (float(static.origin.x), float(static.origin.y))
        self.shape = data.shape
        self.frame = GridFrame(self.origin, self.resolution, self.shape)
        self.static = data >= 50
        self.prob = np.full(self.shape, self.params.prior, dtype=np.float64)
        self.prob[self.static] = 1.0
        self.lidar_seen = np.zeros(self.shape, dtype=np.bool_)
        self.camera_seen = np.zeros(self.shape, dtype=np.bool_)
        self._hit = np.zeros(self.shape, dtype=np.bool_)
        self.los_segments = _as_segments(los_segments)
        self.updates = 0
        self._entropy = self.entropy_exact()

    # ------------------------------------------------------------------ updates
    def update(self, fov: FoV, segments_for_los: Any = None, hits: np.ndarray | None = None) -> int:
        """Observe ``fov``: visible non-static cells are seen free. Blockers are ``segments_for_los`` or
        the map's default ``los_segments``, plus ``hits``: (K, 2) world points of sensor returns (e.g. a
        scan's points), whose cells are seen occupied and which hide what lies behind them (an unmapped
        box shadows the floor behind it). Returns how many cells were seen."""
        if fov.kind not in ("lidar", "camera"):
            raise InputError(f"FoV kind must be 'lidar' or 'camera', got {fov.kind!r}", key="kind")
        segs = self.los_segments if segments_for_los is None else _as_segments(segments_for_los)
        xmin, ymin, xmax, ymax = fov.bounds()
        box = self._fov_box(xmin, ymin, xmax, ymax)
        if box is None:
            return 0
        r0, r1, c0, c1 = box
        ox, oy = float(fov.origin[0]), float(fov.origin[1])
        vis = _visibility(segs, ox, oy, xmin, ymin, xmax, ymax, fov.max_range)
        if hits is not None and len(hits):
            _block_at_hits(np.ascontiguousarray(np.asarray(hits, dtype=np.float64).reshape(-1, 2)), ox, oy,
                           0.5 * self.resolution, vis)
        model = self.params.lidar if fov.kind == "lidar" else self.params.camera
        hit_cells = self._mark_hits(hits)
        tol = (self.resolution * math.sqrt(0.5) if self.params.los_tolerance is None
               else float(self.params.los_tolerance))
        seen = self.lidar_seen if fov.kind == "lidar" else self.camera_seen
        poly = np.ascontiguousarray(np.asarray(fov.polygon, dtype=np.float64))
        n, dh = _fov_update(self.prob, self.static, seen, self._hit, r0, r1, c0, c1,
                            self.origin[0], self.origin[1], self.resolution, ox, oy, poly, vis, tol,
                            model.p_detect, model.p_false_alarm)
        if hit_cells is not None:
            self._hit[hit_cells] = False
        self._entropy += dh / math.log(self.params.entropy_base)
        self.updates += 1
        return int(n)

    def _fov_box(self, xmin: float, ymin: float, xmax: float, ymax: float) -> tuple[int, int, int, int] | None:
        """Rows r0:r1 and columns c0:c1 of the cells the bounding box touches, None when it misses the grid
        (the cells of its corners as GridFrame.world_to_cell finds them, for a grid without yaw)."""
        (gx, gy), res = self.origin, self.resolution
        clo, chi = math.floor((xmin - gx) / res), math.floor((xmax - gx) / res)
        rlo, rhi = math.floor((ymin - gy) / res), math.floor((ymax - gy) / res)
        c0, c1 = max(0, clo), min(self.shape[1], chi + 1)
        r0, r1 = max(0, rlo), min(self.shape[0], rhi + 1)
        if r0 >= r1 or c0 >= c1:
            return None
        return r0, r1, c0, c1

    def _mark_hits(self, hits: np.ndarray | None):
        if hits is None or len(hits) == 0:
            return None
        rows, cols, ok = self.world_to_cell(np.asarray(hits, dtype=float).reshape(-1, 2))
        cells = (rows[ok], cols[ok])
        self._hit[cells] = True
        return cells

    # ------------------------------------------------------------------ queries
    def world_to_cell(self, xy: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(rows, cols, in_bounds) of (N, 2) world points, rows and cols clipped onto the grid."""
        return self.frame.clipped_cells(xy)

    def camera_seen_at(self, xy: np.ndarray) -> np.ndarray:
        """Whether each (N, 2) world point lies in a camera-seen cell (False outside the grid).

        This is the ``camera_seen_fn`` RegionTracker.update expects."""
        rows, cols, ok = self.world_to_cell(xy)
        return self.camera_seen[rows, cols] & ok

    def lidar_seen_at(self, xy: np.ndarray) -> np.ndarray:
        rows, cols, ok = self.world_to_cell(xy)
        return self.lidar_seen[rows, cols] & ok

    def entropy(self) -> float:
        """H(M_t) of eq. 1 (maintained incrementally; O(1))."""
        return max(0.0, self._entropy)

    def entropy_exact(self) -> float:
        """H(M_t) recomputed from every cell, with 0 log 0 = 0."""
        return float(_entropy_sum(self.prob.ravel())) / math.log(self.params.entropy_base)

    def observed_fraction(self) -> float:
        """Share of non-static cells seen by any sensor."""
        free = ~self.static
        n = int(free.sum())
        return float(((self.lidar_seen | self.camera_seen) & free).sum()) / n if n else 1.0

    def to_occupancy_data(self) -> np.ndarray:
        """nav_msgs/OccupancyGrid data (H, W) int8: round(100 p), -1 for non-static cells never seen."""
        out = np.rint(self.prob * 100.0).astype(np.int8)
        out[~(self.static | self.lidar_seen | self.camera_seen)] = -1
        return out


def _as_segments(segments: Any) -> np.ndarray:
    if segments is None:
        return np.zeros((0, 4), dtype=np.float64)
    segs = getattr(segments, "segments", segments)
    segs = np.ascontiguousarray(np.asarray(segs, dtype=np.float64).reshape(-1, 4))
    return segs


def _visibility(segs: np.ndarray, ox: float, oy: float, xmin: float, ymin: float, xmax: float, ymax: float,
                max_range: float) -> np.ndarray:
    """Nearest blocking distance per diamond-angle bin around (ox, oy), from segments meeting the box."""
    vis = np.full(_N_BINS, np.inf)
    if len(segs):
        _fill_visibility(segs, ox, oy, xmin, ymin, xmax, ymax, vis, _BIN_DIRS)
    return vis


def _bin_directions() -> np.ndarray:
    """Unit direction of each diamond-angle bin centre."""
    a = (np.arange(_N_BINS) + 0.5) * 4.0 / _N_BINS
    # inverse of the diamond angle (see _diamond): quadrants in order +x+y, -x+y, -x-y, +x-y
    x = np.select([a < 1, a < 2, a < 3], [1 - a, 1 - a, a - 3], a - 3)
    y = np.select([a < 1, a < 2, a < 3], [a, 2 - a, 2 - a], a - 4)
    d = np.column_stack([x, y])
    return d / np.linalg.norm(d, axis=1)[:, None]


@njit(cache=True, inline="always")
def _diamond(dx: float, dy: float) -> float:
    """Monotonic angle surrogate in [0, 4): 0 along +x, 1 along +y, 2 along -x, 3 along -y."""
    s = abs(dx) + abs(dy)
    if s == 0.0:
        return 0.0
    p = dy / s
    a = 2.0 - p if dx < 0.0 else p
    return a + 4.0 if a < 0.0 else a


@njit(cache=True)
def _fill_visibility(segs, ox, oy, xmin, ymin, xmax, ymax, vis, dirs):
    """Nearest distance per bin to the segments whose bounding box meets the box (xmin, ymin, xmax, ymax)."""
    nb = vis.shape[0]
    scale = nb / 4.0
    for k in range(segs.shape[0]):
        if (max(segs[k, 0], segs[k, 2]) < xmin or min(segs[k, 0], segs[k, 2]) > xmax
                or max(segs[k, 1], segs[k, 3]) < ymin or min(segs[k, 1], segs[k, 3]) > ymax):
            continue
        ax, ay = segs[k, 0] - ox, segs[k, 1] - oy
        bx, by = segs[k, 2] - ox, segs[k, 3] - oy
        ex, ey = bx - ax, by - ay
        ba = int(_diamond(ax, ay) * scale) % nb
        bb = int(_diamond(bx, by) * scale) % nb
        # walk the shorter arc between the end bins
        span = (bb - ba) % nb
        start = ba
        if span > nb // 2:
            span = (ba - bb) % nb
            start = bb
        da = math.sqrt(ax * ax + ay * ay)
        db = math.sqrt(bx * bx + by * by)
        dend = min(da, db)
        for i in range(span + 1):
            b = (start + i) % nb
            ux, uy = dirs[b, 0], dirs[b, 1]
            den = ux * ey - uy * ex
            t = dend
            if abs(den) > 1e-12:
                tt = (ax * ey - ay * ex) / den
                u = (ax * uy - ay * ux) / den
                if 0.0 <= u <= 1.0 and tt >= 0.0:
                    t = tt
            if t < vis[b]:
                vis[b] = t


@njit(cache=True)
def _block_at_hits(hits, ox, oy, half_cell, vis):
    """Each return hides the bins its cell spans (half a cell either side) beyond its range."""
    nb = vis.shape[0]
    scale = nb / 4.0
    for i in range(hits.shape[0]):
        dx, dy = hits[i, 0] - ox, hits[i, 1] - oy
        d = math.sqrt(dx * dx + dy * dy)
        if d <= half_cell:
            continue
        centre = _diamond(dx, dy) * scale
        # d(diamond angle) / d(angle) = 1 / (|cos| + |sin|)^2 (between 1/2 and 1)
        rate = 1.0 / ((abs(dx) + abs(dy)) / d) ** 2
        span = int(math.ceil((half_cell / d) * rate * scale))
        for k in range(-span, span + 1):
            b = (int(centre) + k) % nb
            if d < vis[b]:
                vis[b] = d


@njit(cache=True)
def _cell_entropy(p):
    if p <= 0.0 or p >= 1.0:
        return 0.0
    return -(p * math.log(p) + (1.0 - p) * math.log(1.0 - p))


@njit(cache=True)
def _entropy_sum(prob):
    h = 0.0
    for i in range(prob.shape[0]):
        p = prob[i]
        if 0.0 < p < 1.0:
            h -= p * math.log(p) + (1.0 - p) * math.log(1.0 - p)
    return h


@njit(cache=True)
def _fov_update(prob, static, seen, hit, r0, r1, c0, c1, gx, gy, res, ox, oy, poly, vis, tol, pd, pf):
    """Bayes-update visible cells of the box inside the polygon ``poly`` (either orientation); returns
    (cells seen, entropy change in nats)."""
    nb = vis.shape[0]
    scale = nb / 4.0
    nv = poly.shape[0]
    area = 0.0
    for i in range(nv):
        j = (i + 1) % nv
        area += poly[i, 0] * poly[j, 1] - poly[j, 0] * poly[i, 1]
    if area < 0.0:
        poly = poly[::-1].copy()  # counter-clockwise
    # edges as half-planes ea x + eb y + ec >= 0 (counter-clockwise polygon)
    ea, eb, ec = np.empty(nv), np.empty(nv), np.empty(nv)
    for i in range(nv):
        j = (i + 1) % nv
        ea[i] = -(poly[j, 1] - poly[i, 1])
        eb[i] = poly[j, 0] - poly[i, 0]
        ec[i] = -(ea[i] * poly[i, 0] + eb[i] * poly[i, 1])
    n = 0
    dh = 0.0
    for r in range(r0, r1):
        cy = gy + (r + 0.5) * res
        for c in range(c0, c1):
            cx = gx + (c + 0.5) * res
            inside = True
            for i in range(nv):
                if ea[i] * cx + eb[i] * cy + ec[i] < -1e-9:
                    inside = False
                    break
            if not inside:
                continue
            dx, dy = cx - ox, cy - oy
            d = math.sqrt(dx * dx + dy * dy)
            b = int(_diamond(dx, dy) * scale) % nb
            if d > vis[b] + tol:
                continue
            seen[r, c] = True
            n += 1
            if static[r, c]:
                continue
            p = prob[r, c]
            if p <= 0.0 or p >= 1.0:
                continue  # fixed points of Bayes' rule
            if hit[r, c]:
                num, alt = pd * p, pf * (1.0 - p)
            else:
                num, alt = (1.0 - pd) * p, (1.0 - pf) * (1.0 - p)
            den = num + alt
            q = num / den if den > 0.0 else p
            dh += _cell_entropy(q) - _cell_entropy(p)
            prob[r, c] = q
    return n, dh


_BIN_DIRS = _bin_directions()
