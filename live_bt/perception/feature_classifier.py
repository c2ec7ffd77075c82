"""LTF / STF / DF classification of lidar points (paper eqs. 2-4, after EnML, Biswas & Veloso 2017).

Each valid point p of scan i is moved to the map frame by the pose estimate T_i. The vector map is ray
cast from the same pose; the segment a beam hits is the map line l_j that beam corresponds to. Then

    LTF  if exp(-dist(T_i p, l_j)^2 / Sigma_s) > ltf_threshold                      (eq. 2)
    STF  else if exp(-||T_i p - T_k p'||^2 / Sigma_s) > stf_threshold,                (eq. 3)
         p' the nearest non-LTF point of the last K key scans (a grid of cells)     (eq. 4)
    DF   otherwise.

Key scans are the scans kept as history: one every ``keyframe_interval`` seconds or after the sensor
moved ``keyframe_distance`` / turned ``keyframe_angle``; a point is matched only against key scans at
least ``min_match_age`` seconds old, so a walking person does not match where it stood 25 ms earlier.
Invalid readings and readings at min or max range are dropped first.

EnML classifies with the pose its scan matching just optimised, so its scan and map agree to within
sensor noise. A raw odometry-like estimate does not; with ``refine_pose`` the classifier first aligns
the scan to the map lines (a few point-to-line Gauss-Newton steps, in up to ``refine_rounds`` rounds that
cast the map again from the aligned pose), then labels the points.
"""

from __future__ import annotations

import math
from collections import deque
from dataclasses import Field, dataclass
from typing import Any

import numpy as np
from numba import njit

from ..dataclass_mapping import dataclass_from_mapping
from ..errors import InputError
from ..geometry import Pose2D
from ..maps import raycast
from ..scan import LaserScan

LTF, STF, DF = 0, 1, 2
LABEL_NAMES = {LTF: "LTF", STF: "STF", DF: "DF"}

# EnML laser settings (DESIGN.md): std dev 0.05 m, point-to-line distance 0.15-0.25 m, point match 0.15 m
_SIGMA_S = 0.05 ** 2
_LTF_MAX_DISTANCE = 0.2
_STF_MAX_DISTANCE = 0.15
_LIMIT_EPS = 1e-4
_NOT_FLOAT = ("history", "neighbour_beams", "refine_iterations", "refine_pose", "refine_rounds")


def threshold_for_distance(distance: float, sigma_s: float) -> float:
    """The probability threshold of eqs. 2-3 that a distance of ``distance`` metres just meets."""
    return math.exp(-distance * distance / sigma_s)


def distance_for_threshold(threshold: float, sigma_s: float) -> float:
    """The largest distance whose likelihood exp(-d^2 / Sigma_s) still exceeds ``threshold``."""
    return math.sqrt(-sigma_s * math.log(threshold))


@dataclass
class ClassifierParams:
    """Parameters of the classifier; thresholds are the likelihood cut-offs of eqs. 2 and 3.

    In YAML the thresholds may instead be given as distances, ``ltf_max_distance`` / ``stf_max_distance``
    (metres), which read more naturally: threshold = exp(-d^2 / sigma_s).
    """

    sigma_s: float = _SIGMA_S                 # scalar variance of observations (m^2)
    ltf_threshold: float = threshold_for_distance(_LTF_MAX_DISTANCE, _SIGMA_S)
    stf_threshold: float = threshold_for_distance(_STF_MAX_DISTANCE, _SIGMA_S)
    history: int = 10                         # K: key scans whose non-LTF points STFs are matched against
    min_range: float = 0.0                    # readings at or below max(this, scan.range_min) are dropped
    max_range: float = math.inf               # readings at or above min(this, scan.range_max) are dropped
    neighbour_beams: int = 1                  # also try the lines hit by this many beams on either side
    keyframe_interval: float = 0.5            # s between key scans ...
    keyframe_distance: float = 0.25           # ... or m travelled ...
    keyframe_angle: float = 0.25              # ... or rad turned since the last key scan
    min_match_age: float = 1.0                # s: STFs match key scans at least this old (a walker moves on)
    refine_pose: bool = True                  # align the scan to the map lines before classifying
    refine_gate: float = 0.6                  # m: points this close to a map line steer the alignment
    refine_iterations: int = 5
    refine_rounds: int = 3                    # re-cast the map from the aligned pose and align again, up to this often
    refine_max_shift: float = 0.75            # m: a larger correction is distrusted (estimate kept)
    refine_max_turn: float = 0.15             # rad: likewise

    def __post_init__(self) -> None:
        if not self.sigma_s > 0:
            raise InputError(f"must be > 0, got {self.sigma_s}", key="sigma_s")
        for key in ("ltf_threshold", "stf_threshold"):
            v = getattr(self, key)
            if not 0.0 < v < 1.0:
                raise InputError(f"must be in (0, 1), got {v}", key=key)
        if int(self.history) != self.history or self.history < 1:
            raise InputError(f"must be an integer >= 1, got {self.history}", key="history")
        if int(self.refine_iterations) != self.refine_iterations or self.refine_iterations < 0:
            raise InputError(f"must be an integer >= 0, got {self.refine_iterations}", key="refine_iterations")
        self.refine_iterations = int(self.refine_iterations)
        if int(self.refine_rounds) != self.refine_rounds or self.refine_rounds < 1:
            raise InputError(f"must be an integer >= 1, got {self.refine_rounds}", key="refine_rounds")
        self.refine_rounds = int(self.refine_rounds)
        for key in ("keyframe_interval", "keyframe_distance", "keyframe_angle", "min_match_age", "refine_gate",
                    "refine_max_shift", "refine_max_turn"):
            if not getattr(self, key) >= 0:
                raise InputError(f"must be >= 0, got {getattr(self, key)}", key=key)
        if self.neighbour_beams < 0:
            raise InputError(f"must be >= 0, got {self.neighbour_beams}", key="neighbour_beams")
        if not 0.0 <= self.min_range < self.max_range:
            raise InputError(f"need 0 <= min_range < max_range, got {self.min_range}, {self.max_range}",
                             key="max_range")
        self.history = int(self.history)

    @property
    def ltf_max_distance(self) -> float:
        return distance_for_threshold(self.ltf_threshold, self.sigma_s)

    @property
    def stf_max_distance(self) -> float:
        return distance_for_threshold(self.stf_threshold, self.sigma_s)

    @classmethod
    def from_dict(cls, data: dict[str, Any] | None, where: str | None = None) -> ClassifierParams:
        """Build from a YAML mapping; unknown keys raise InputError naming them (and ``where``).

        ``ltf_max_distance`` / ``stf_max_distance`` (m) may stand for the thresholds they imply."""
        return dataclass_from_mapping(cls, data, "classifier", error=InputError, where=where,
                                      aliases={"ltf_max_distance": ("ltf_threshold", _threshold_from_distance),
                                               "stf_max_distance": ("stf_threshold", _threshold_from_distance)},
                                      convert=_as_float)


def _threshold_from_distance(distance: Any, data: dict[str, Any]) -> float:
    """The threshold whose LTF / STF distance is ``distance`` under the mapping's sigma_s."""
    d = float(distance)
    if not d > 0:
        raise ValueError(f"must be > 0, got {d}")
    return threshold_for_distance(d, float(data.get("sigma_s", _SIGMA_S)))


def _as_float(key: str, value: Any, f: Field) -> Any:
    """Numbers are floats, except the counts and switches of _NOT_FLOAT."""
    return value if f.name in _NOT_FLOAT else float(value)


@dataclass
class Classification:
    """One classified scan: map-frame ``points`` (N, 2), ``labels`` (N,) uint8 LTF=0 / STF=1 / DF=2,
    the scan beam of each point, the pose used, the scan stamp, and ``expected`` (N, 2): where the
    ray cast of the map from the same pose put each beam's return (NaN where the map has nothing).
    ``pose`` is the pose the points were placed with (the estimate, aligned to the map when
    ``refine_pose``); ``estimate`` the pose given to classify."""

    points: np.ndarray
    labels: np.ndarray
    beams: np.ndarray
    pose: Pose2D
    stamp: float = 0.0
    expected: np.ndarray | None = None
    estimate: Pose2D | None = None

    def of(self, label: int) -> np.ndarray:
        """Points carrying ``label``."""
        return self.points[self.labels == label]

    def counts(self) -> dict[str, int]:
        return {name: int(np.count_nonzero(self.labels == k)) for k, name in LABEL_NAMES.items()}


class FeatureClassifier:
    """Classifies scans of one sensor against a vector map, keeping that sensor's key-scan history."""

    def __init__(self, vmap: Any, params: ClassifierParams | None = None):
        self.params = params or ClassifierParams()
        segs = np.asarray(getattr(vmap, "segments", vmap), dtype=np.float64).reshape(-1, 4)
        self.segments = np.ascontiguousarray(segs)
        self._caster = raycast.RayCaster(self.segments) if hasattr(raycast, "RayCaster") else None
        # each map line in normal form n . p = c; degenerate segments fall back to point distance
        e = self.segments[:, 2:] - self.segments[:, :2]
        length = np.hypot(e[:, 0], e[:, 1])
        self._degenerate = length < 1e-9
        safe = np.where(self._degenerate, 1.0, length)
        self._normal = np.column_stack([-e[:, 1] / safe, e[:, 0] / safe])
        self._offset = np.einsum("ij,ij->i", self._normal, self.segments[:, :2])
        self._history: deque[tuple[int, float, np.ndarray]] = deque(maxlen=self.params.history)
        self._seq = 0
        self._tree: _PointGrid | None = None
        self._tree_key: tuple[int, int] = (-1, -1)
        self._last_key: tuple[Pose2D, float] | None = None
        self._beam_key: tuple[float, float, int] | None = None
        self._beam_trig: tuple[np.ndarray, np.ndarray, np.ndarray] = (np.zeros(0), np.zeros(0), np.zeros(0))

    def _beams(self, scan: LaserScan) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The scan's beam angles in the sensor frame and their cosines and sines (kept while the sensor's
        geometry stays the same)."""
        key = (scan.angle_min, scan.angle_increment, len(scan.ranges))
        if key != self._beam_key:
            angles = scan.angles
            self._beam_trig = (angles, np.cos(angles), np.sin(angles))
            self._beam_key = key
        return self._beam_trig

    def reset(self) -> None:
        """Forget the key-scan history (e.g. after a relocalization)."""
        self._history.clear()
        self._tree = None
        self._tree_key = (-1, -1)
        self._last_key = None

    def classify(self, scan: LaserScan, pose: Pose2D) -> Classification:
        """Label every valid point of ``scan`` taken from sensor pose ``pose`` (map frame).

        With ``refine_pose`` the pose is first aligned to the map (see ``_refine``), as a scan-matching
        localizer such as EnML would have done; the Classification carries the pose used."""
        p = self.params
        ranges = np.asarray(scan.ranges, dtype=np.float64)
        lo, hi = max(scan.range_min, p.min_range), min(scan.range_max, p.max_range)
        # a reading within _LIMIT_EPS of min or max range is a limit reading (float32 ranges round)
        valid = np.isfinite(ranges) & (ranges > lo + _LIMIT_EPS) & (ranges < hi - _LIMIT_EPS)
        beams = np.flatnonzero(valid)
        angles, cos_a, sin_a = self._beams(scan)
        r = ranges[beams]
        local = np.column_stack([r * cos_a[beams], r * sin_a[beams]])
        labels = np.full(len(beams), DF, dtype=np.uint8)
        expected = np.full((len(beams), 2), np.nan)
        used = pose
        if len(beams) and len(self.segments):
            predicted, index = self._cast(pose, pose.yaw + angles, hi)
            if p.refine_pose and p.refine_iterations:
                for _ in range(p.refine_rounds):
                    refined = self._refine(pose, used, local, beams, index)
                    if refined is None:
                        break
                    step = refined.distance_to(used) + abs(math.remainder(refined.yaw - used.yaw, 2 * math.pi))
                    used = refined
                    predicted, index = self._cast(used, used.yaw + angles, hi)
                    if step < 1e-3:
                        break
            points = used.transform_points(local)
            _label_ltf(np.ascontiguousarray(points), beams, index, self._normal, self._offset, self.segments,
                       self._degenerate, p.neighbour_beams, p.sigma_s, p.ltf_threshold, labels)
            expected = self._expected(used, angles, beams, index, predicted)
        else:
            points = pose.transform_points(local)
        rest = np.flatnonzero(labels != LTF)
        grid = self._match_tree(float(scan.stamp))
        if len(rest) and grid is not None:
            _label_stf(np.ascontiguousarray(points), rest, grid.origin, grid.cell, grid.shape, grid.start,
                       grid.points, p.sigma_s, p.stf_threshold, labels)
        result = Classification(points, labels, beams, used, float(scan.stamp), expected, pose)
        self._remember(result)
        return result

    @staticmethod
    def _expected(pose: Pose2D, angles: np.ndarray, beams: np.ndarray, index: np.ndarray, predicted: np.ndarray
                  ) -> np.ndarray:
        """Where the map says each valid beam (sensor-frame ``angles``) should return, NaN where it has nothing."""
        return _expected_kernel(pose.x, pose.y, pose.yaw, angles, beams, index, predicted)

    def _refine(self, pose: Pose2D, start: Pose2D, local: np.ndarray, beams: np.ndarray, index: np.ndarray
                ) -> Pose2D | None:
        """Point-to-line Gauss-Newton alignment of the scan to the map lines its beams correspond to
        (``index``: the lines hit by a ray cast from ``start``), starting from ``start``.

        Minimises sum_j w_j (n_j . T p_j - c_j)^2 over T = (x, y, yaw), with Cauchy weights and only points
        within ``refine_gate`` of their line; directions the scan does not constrain (a corridor's axis)
        get no correction. The correspondences of a cast from a pose a few decimetres off are wrong near
        corners and door jambs, hence the caller's rounds (cast again from the result, align again).
        Returns None when too few points agree or the correction from the estimate ``pose`` is
        implausibly large."""
        p = self.params
        x, y, yaw, ok = _refine_kernel(np.ascontiguousarray(local), beams.astype(np.int64), index, self._normal,
                                       self._offset, self.segments, self._degenerate, p.neighbour_beams,
                                       start.x, start.y, start.yaw, p.refine_gate, p.refine_iterations)
        if not ok:
            return None
        if (math.hypot(x - pose.x, y - pose.y) > p.refine_max_shift
                or abs(math.remainder(yaw - pose.yaw, 2 * math.pi)) > p.refine_max_turn):
            return None
        return Pose2D(x, y, math.remainder(yaw, 2 * math.pi))

    def _cast(self, pose: Pose2D, world_angles: np.ndarray, reach: float) -> tuple[np.ndarray, np.ndarray]:
        """Predicted ranges and hit segment per beam (the analytic ray cast of the map)."""
        reach = reach + 1.0 if math.isfinite(reach) else 1e6
        if self._caster is not None:
            ranges, index = self._caster.cast(pose.x, pose.y, world_angles, 0.0, reach)
        else:
            ranges, index = raycast.cast_rays(self.segments, pose.x, pose.y, world_angles, 0.0, reach)
        return np.asarray(ranges, dtype=np.float64), np.asarray(index, dtype=np.int64)

    def _best_lines(self, points: np.ndarray, beams: np.ndarray, index: np.ndarray, n_beams: int
                    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """For each point, the map line its beam (or a neighbouring beam) corresponds to that lies closest:
        (distance, line index (0 where none), signed distance n . p - c). Inf distance where no beam hit."""
        return _best_lines_kernel(np.ascontiguousarray(points), beams.astype(np.int64), index, self._normal,
                                  self._offset, self.segments, self._degenerate, self.params.neighbour_beams)

    def _match_tree(self, now: float) -> _PointGrid | None:
        """Grid over the non-LTF points of the key scans at least ``min_match_age`` old (eq. 4's p')."""
        old = [(seq, pts) for seq, stamp, pts in self._history if now - stamp >= self.params.min_match_age]
        key = (old[0][0], old[-1][0]) if old else (-1, -1)
        if key != self._tree_key:
            pts = np.concatenate([pts for _, pts in old]) if old else np.zeros((0, 2))
            self._tree = _PointGrid(pts, 3.0 * self.params.stf_max_distance) if len(pts) else None
            self._tree_key = key
        return self._tree

    def _remember(self, result: Classification) -> None:
        """Keep the non-LTF points of key scans (already in the map frame, T_k p) for eq. 4."""
        p = self.params
        if self._last_key is not None:
            last_pose, last_stamp = self._last_key
            moved = last_pose.distance_to(result.pose) >= p.keyframe_distance
            turned = abs(math.remainder(result.pose.yaw - last_pose.yaw, 2 * math.pi)) >= p.keyframe_angle
            waited = result.stamp - last_stamp >= p.keyframe_interval
            if not (moved or turned or waited):
                return
        self._last_key = (result.pose, result.stamp)
        self._seq += 1
        self._history.append((self._seq, result.stamp, result.points[result.labels != LTF]))


class _PointGrid:
    """Points (M, 2) bucketed in square cells of side at least ``cell`` (CSR: ``start`` per cell, ``points``
    sorted by cell), for nearest-point queries that only need the 3 x 3 cells around a query."""

    def __init__(self, pts: np.ndarray, cell: float):
        pts = np.ascontiguousarray(pts, dtype=np.float64)
        lo = pts.min(axis=0)
        extent = float((pts.max(axis=0) - lo).max())
        cell = max(cell, extent / 512.0, 1e-6)
        self.origin = np.ascontiguousarray(lo)
        self.cell = cell
        self.shape = np.array([int(extent / cell) + 1, int(extent / cell) + 1], dtype=np.int64)
        self.start, self.points = _bucket_points(pts, self.origin, cell, self.shape)


# ----------------------------------------------------------------------------- compiled kernels
@njit(cache=True)
def _best_lines_kernel(points, beams, index, normal, offset, segs, degenerate, k):
    n = points.shape[0]
    n_beams = index.shape[0]
    best = np.full(n, np.inf)
    line = np.zeros(n, dtype=np.int64)
    signed = np.zeros(n)
    for i in range(n):
        px, py = points[i, 0], points[i, 1]
        for off in range(-k, k + 1):
            b = min(max(beams[i] + off, 0), n_beams - 1)
            sg = index[b]
            if sg < 0:
                continue
            sd = normal[sg, 0] * px + normal[sg, 1] * py - offset[sg]
            d = math.hypot(px - segs[sg, 0], py - segs[sg, 1]) if degenerate[sg] else abs(sd)
            if d < best[i]:
                best[i] = d
                line[i] = sg
                signed[i] = sd
    return best, line, signed


@njit(cache=True)
def _label_ltf(points, beams, index, normal, offset, segs, degenerate, k, sigma_s, threshold, labels):
    """Label LTF (in ``labels``) the points whose best line's likelihood exp(-d^2 / sigma_s) exceeds ``threshold``."""
    dist, _, _ = _best_lines_kernel(points, beams, index, normal, offset, segs, degenerate, k)
    for i in range(dist.shape[0]):
        d = dist[i]
        if math.exp(-d * d / sigma_s) > threshold:
            labels[i] = LTF


@njit(cache=True)
def _bucket_points(pts, origin, cell, shape):
    """CSR cell starts (nx * ny + 1) and the points sorted by cell (counting sort, column-major cells)."""
    nx, ny = shape[0], shape[1]
    m = pts.shape[0]
    cells = np.empty(m, dtype=np.int64)
    start = np.zeros(nx * ny + 1, dtype=np.int64)
    for i in range(m):
        cx = min(nx - 1, max(0, int(math.floor((pts[i, 0] - origin[0]) / cell))))
        cy = min(ny - 1, max(0, int(math.floor((pts[i, 1] - origin[1]) / cell))))
        cells[i] = cx * ny + cy
        start[cells[i] + 1] += 1
    for c in range(nx * ny):
        start[c + 1] += start[c]
    fill = start[:-1].copy()
    out = np.empty((m, 2))
    for i in range(m):
        k = fill[cells[i]]
        out[k, 0], out[k, 1] = pts[i, 0], pts[i, 1]
        fill[cells[i]] = k + 1
    return start, out


@njit(cache=True)
def _label_stf(points, rest, origin, cell, shape, start, grid_points, sigma_s, threshold, labels):
    """Label STF the points ``rest`` whose nearest grid point p' gives exp(-|p - p'|^2 / sigma_s) > ``threshold``.

    The nearest is sought in the 3 x 3 cells around the point; one outside lies at least a cell away, so a
    nearest found closer than that is the true one (the same squared distance dx^2 + dy^2 and its sqrt that a
    KD-tree query returns), and without one the point is no STF (the cell is 3 STF distances)."""
    nx, ny = shape[0], shape[1]
    limit = cell * cell * (1.0 - 1e-6)
    for k in range(rest.shape[0]):
        i = rest[k]
        qx, qy = points[i, 0], points[i, 1]
        cx = int(math.floor((qx - origin[0]) / cell))
        cy = int(math.floor((qy - origin[1]) / cell))
        best = np.inf
        for a in range(max(0, cx - 1), min(nx, cx + 2)):
            for b in range(max(0, cy - 1), min(ny, cy + 2)):
                c = a * ny + b
                for j in range(start[c], start[c + 1]):
                    dx, dy = qx - grid_points[j, 0], qy - grid_points[j, 1]
                    d2 = dx * dx + dy * dy
                    if d2 < best:
                        best = d2
        if best < limit:
            nearest = math.sqrt(best)
            if math.exp(-nearest * nearest / sigma_s) > threshold:
                labels[i] = STF


@njit(cache=True)
def _expected_kernel(x, y, yaw, angles, beams, index, predicted):
    """(N, 2) map-frame returns of beams ``beams`` at range ``predicted`` from pose (x, y, yaw); NaN where
    ``index`` says the beam hit nothing."""
    out = np.empty((beams.shape[0], 2))
    for i in range(beams.shape[0]):
        b = beams[i]
        if index[b] < 0:
            out[i, 0] = out[i, 1] = np.nan
        else:
            a = yaw + angles[b]
            out[i, 0] = x + predicted[b] * math.cos(a)
            out[i, 1] = y + predicted[b] * math.sin(a)
    return out


@njit(cache=True)
def _refine_kernel(local, beams, index, normal, offset, segs, degenerate, k, x, y, yaw, gate, iterations):
    """Gauss-Newton on point-to-line residuals with Cauchy weights; returns (x, y, yaw, ok)."""
    scale2 = 0.15 * 0.15  # Cauchy scale of the residuals (m^2)
    n = local.shape[0]
    pts = np.empty((n, 2))
    for _ in range(iterations):
        c, s = math.cos(yaw), math.sin(yaw)
        for i in range(n):
            pts[i, 0] = x + c * local[i, 0] - s * local[i, 1]
            pts[i, 1] = y + s * local[i, 0] + c * local[i, 1]
        dist, line, signed = _best_lines_kernel(pts, beams, index, normal, offset, segs, degenerate, k)
        h = np.zeros((3, 3))
        g = np.zeros(3)
        used = 0
        for i in range(n):
            sg = line[i]
            if not dist[i] < gate or degenerate[sg]:
                continue
            used += 1
            r = signed[i]
            w = 1.0 / (1.0 + r * r / scale2)
            jx, jy = normal[sg, 0], normal[sg, 1]
            jt = jy * (pts[i, 0] - x) - jx * (pts[i, 1] - y)
            j = (jx, jy, jt)
            for a in range(3):
                g[a] += w * j[a] * r
                for b in range(3):
                    h[a, b] += w * j[a] * j[b]
        if used < 10:
            return x, y, yaw, False
        damp = 1e-6 * (h[0, 0] + h[1, 1] + h[2, 2]) + 1e-9
        for a in range(3):
            h[a, a] += damp
        step = np.linalg.solve(h, -g)
        x += step[0]
        y += step[1]
        yaw += step[2]
        if math.hypot(step[0], step[1]) < 1e-4 and abs(step[2]) < 1e-5:
            break
    return x, y, yaw, True
