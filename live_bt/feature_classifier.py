"""LTF / STF / DF classification of lidar points (paper eqs. 2-4, after EnML, Biswas & Veloso 2017).

Each valid point p of scan i is moved to the map frame by the pose estimate T_i. The vector map is ray
cast from the same pose; the segment a beam hits is the map line l_j that beam corresponds to. Then

    LTF  if exp(-dist(T_i p, l_j)^2 / Sigma_s) > ltf_threshold                      (eq. 2)
    STF  else if exp(-||T_i p - T_k p'||^2 / Sigma_s) > stf_threshold,                (eq. 3)
         p' the nearest non-LTF point of the last K key scans (cKDTree)              (eq. 4)
    DF   otherwise.

Key scans are the scans kept as history: one every ``keyframe_interval`` seconds or after the sensor
moved ``keyframe_distance`` / turned ``keyframe_angle``, so a slowly walking person does not match
itself a few milliseconds later. Invalid readings and readings at min or max range are dropped first.
"""

from __future__ import annotations

import math
from collections import deque
from dataclasses import dataclass, fields
from typing import Any

import numpy as np
from scipy.spatial import cKDTree

from . import raycast
from .errors import InputError
from .geometry import Pose2D
from .scan import LaserScan

LTF, STF, DF = 0, 1, 2
LABEL_NAMES = {LTF: "LTF", STF: "STF", DF: "DF"}

# EnML laser settings (DESIGN.md): std dev 0.05 m, point-to-line distance 0.15-0.25 m, point match 0.15 m
_SIGMA_S = 0.05 ** 2
_LTF_MAX_DISTANCE = 0.2
_STF_MAX_DISTANCE = 0.15
_LIMIT_EPS = 1e-4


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

    def __post_init__(self) -> None:
        if not self.sigma_s > 0:
            raise InputError(f"must be > 0, got {self.sigma_s}", key="sigma_s")
        for key in ("ltf_threshold", "stf_threshold"):
            v = getattr(self, key)
            if not 0.0 < v < 1.0:
                raise InputError(f"must be in (0, 1), got {v}", key=key)
        if int(self.history) != self.history or self.history < 1:
            raise InputError(f"must be an integer >= 1, got {self.history}", key="history")
        for key in ("keyframe_interval", "keyframe_distance", "keyframe_angle"):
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
        """Build from a YAML mapping; unknown keys raise InputError naming them (and ``where``)."""
        data = dict(data or {})
        names = {f.name for f in fields(cls)}
        aliases = {"ltf_max_distance": "ltf_threshold", "stf_max_distance": "stf_threshold"}
        for key in sorted(set(data) - names - set(aliases)):
            raise InputError(f"unknown classifier parameter; valid: {sorted(names | set(aliases))}", where, key)
        for alias, target in aliases.items():
            if alias in data:
                if target in data:
                    raise InputError(f"give either {alias} or {target}, not both", where, alias)
                d = float(data.pop(alias))
                if not d > 0:
                    raise InputError(f"must be > 0, got {d}", where, alias)
                data[target] = threshold_for_distance(d, float(data.get("sigma_s", _SIGMA_S)))
        try:
            return cls(**{k: (float(v) if k != "history" and k != "neighbour_beams" else v)
                          for k, v in data.items()})
        except InputError as e:
            raise InputError(e.message, where, e.key) from None
        except (TypeError, ValueError) as e:
            raise InputError(f"bad value: {e}", where) from None


@dataclass
class Classification:
    """One classified scan: map-frame ``points`` (N, 2), ``labels`` (N,) uint8 LTF=0 / STF=1 / DF=2,
    the scan beam of each point, the pose used, the scan stamp, and ``expected`` (N, 2): where the
    ray cast of the map from the same pose put each beam's return (NaN where the map has nothing)."""

    points: np.ndarray
    labels: np.ndarray
    beams: np.ndarray
    pose: Pose2D
    stamp: float = 0.0
    expected: np.ndarray | None = None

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
        self._history: deque[np.ndarray] = deque(maxlen=self.params.history)
        self._tree: cKDTree | None = None
        self._last_key: tuple[Pose2D, float] | None = None

    def reset(self) -> None:
        """Forget the key-scan history (e.g. after a relocalization)."""
        self._history.clear()
        self._tree = None
        self._last_key = None

    def classify(self, scan: LaserScan, pose: Pose2D) -> Classification:
        """Label every valid point of ``scan`` taken from sensor pose ``pose`` (map frame)."""
        p = self.params
        ranges = np.asarray(scan.ranges, dtype=np.float64)
        lo, hi = max(scan.range_min, p.min_range), min(scan.range_max, p.max_range)
        # a reading within _LIMIT_EPS of min or max range is a limit reading (float32 ranges round)
        valid = np.isfinite(ranges) & (ranges > lo + _LIMIT_EPS) & (ranges < hi - _LIMIT_EPS)
        beams = np.flatnonzero(valid)
        world_angles = pose.yaw + scan.angles
        c, s = np.cos(world_angles[beams]), np.sin(world_angles[beams])
        r = ranges[beams]
        points = np.column_stack([pose.x + r * c, pose.y + r * s])
        labels = np.full(len(beams), DF, dtype=np.uint8)
        expected = np.full((len(beams), 2), np.nan)
        if len(beams):
            predicted, index = self._cast(pose, world_angles, hi)
            mapped = index[beams] >= 0
            expected[mapped] = np.column_stack([pose.x + predicted[beams] * c, pose.y + predicted[beams] * s])[mapped]
            dist = self._line_distance(points, beams, index, len(ranges))
            labels[np.exp(-dist * dist / p.sigma_s) > p.ltf_threshold] = LTF
            rest = np.flatnonzero(labels != LTF)
            if len(rest) and self._tree is not None:
                nearest, _ = self._tree.query(points[rest], k=1)
                labels[rest[np.exp(-nearest * nearest / p.sigma_s) > p.stf_threshold]] = STF
        result = Classification(points, labels, beams, pose, float(scan.stamp), expected)
        self._remember(result)
        return result

    def _cast(self, pose: Pose2D, world_angles: np.ndarray, reach: float) -> tuple[np.ndarray, np.ndarray]:
        """Predicted ranges and hit segment per beam (the analytic ray cast of the map)."""
        reach = reach + 1.0 if math.isfinite(reach) else 1e6
        if self._caster is not None:
            ranges, index = self._caster.cast(pose.x, pose.y, world_angles, 0.0, reach)
        else:
            ranges, index = raycast.cast_rays(self.segments, pose.x, pose.y, world_angles, 0.0, reach)
        return np.asarray(ranges, dtype=np.float64), np.asarray(index, dtype=np.int64)

    def _line_distance(self, points: np.ndarray, beams: np.ndarray, index: np.ndarray, n_beams: int) -> np.ndarray:
        """Distance of each point to the map line its beam (or a neighbouring beam) corresponds to."""
        best = np.full(len(points), np.inf)
        if len(self.segments) == 0:
            return best
        k = self.params.neighbour_beams
        for off in range(-k, k + 1):
            seg = index[np.clip(beams + off, 0, n_beams - 1)]
            hit = seg >= 0
            sg = np.where(hit, seg, 0)
            d = np.abs(np.einsum("ij,ij->i", points, self._normal[sg]) - self._offset[sg])
            if self._degenerate.any():
                dp = np.hypot(points[:, 0] - self.segments[sg, 0], points[:, 1] - self.segments[sg, 1])
                d = np.where(self._degenerate[sg], dp, d)
            best = np.minimum(best, np.where(hit, d, np.inf))
        return best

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
        self._history.append(result.points[result.labels != LTF])
        pts = np.concatenate(list(self._history)) if self._history else np.zeros((0, 2))
        self._tree = cKDTree(pts) if len(pts) else None
