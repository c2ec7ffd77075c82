"""Object tracks: the team's detections associated into one track per object, confirmed or deleted on evidence.

Detections (live_bt.detection) name a class and a position estimate in the map frame; nothing says which
object they are. A detection joins the nearest track of its class within a Mahalanobis gate (distance over
the combined 1-sigma of the track's mean and the detection; a detection's spread is the camera's
``position_std`` and the pose estimate's ``pose_std`` together), else it starts a track. A track is a static
object under a Kalman filter, i.e. the inverse-variance weighted mean of its detections; a detection is gated
and weighed against the track's variance floored at the pose estimate's (``pose_std``): the drift that placed
the track's detections is common to them, so averaging them never locates the object better than that.

Whether a track is an object is a sequential probability ratio test of its log-likelihood ratio (object vs
false alarms; Blackman & Popoli 1999, sec. 6.2). A new track starts at ln(P_D rho / lambda) (``rho`` the
prior density of objects, ``lambda`` the false-alarm density per m^2 and frame); a detection in its gate
adds ln(P_D N(d; 0, S) / lambda); a camera frame that had it in view (``look``: inside the FoV by
``edge_margin``, line of sight on the static map) and gave it no detection adds ln(1 - P_D). P_D is the
per-frame detection probability at the camera's range: ``p_detect`` holds it per ``p_detect_bin`` m bin, read
linearly between the bins' centres (and to 0 at the table's end), since a bin's mean overstates P_D at its far
end where the detector's rate falls steeply (3-4 m), and a far viewpoint looks from there. The track is
scored against a second null hypothesis too: a look-alike (a black bag taken for a suitcase) detected at
``lookalike_factor`` times P_D, from even odds: a hit adds ln(1 / factor), a miss ln((1 - P_D) / (1 - factor
P_D)). The track's score is the smaller of the two; it is confirmed at ln((1 - beta) / alpha) and deleted at
ln(beta / (1 - alpha)): sparse false alarms that a robot passes again and again, and look-alikes seen at a
fraction of an object's rate, die on the frames that saw nothing there. At most ``max_tracks`` are kept, the
unconfirmed ones seen longest ago dropped first.
"""

from __future__ import annotations

import math
from collections import deque
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ..dataclass_mapping import dataclass_from_mapping
from ..detection import Detection
from ..errors import InputError
from ..fov import FoV
from ..maps.raycast import RayCaster


@dataclass
class TrackParams:
    """Gating, the track score's evidence and thresholds, and the store size (see the module docstring)."""

    gate: float = 3.0               # Mahalanobis gate in sigmas of the combined spread (2-D chi-square: 1 % of
                                    # true hits out)
    max_distance: float = 1.5       # m: never associate a detection farther than this from a track
    default_std: float = 0.3        # m: 1-sigma of a detection that gives no position_std (depth noise and drift)
    pose_std: float = 0.15          # m: 1-sigma of the pose estimate that placed a detection, added to its
                                    # position_std (the camera's own noise): indoor lidar localization (AMCL's
                                    # 0.1-0.2 m)
    p_detect: list[float] = field(default_factory=lambda: [0.91, 0.85, 0.88, 0.88, 0.76, 0.56, 0.38, 0.16])
                                    # per-frame detection probability of an object in view, per range bin
                                    # (benchmarks/track_calibration.py); linear between bin centres, 0 at
                                    # and beyond the last bin's end
    p_detect_bin: float = 0.5       # m: width of the p_detect range bins (P_D halves from 3 to 3.5 m: coarser
                                    # bins overstate it at a bin's far end, where a far viewpoint looks from)
    false_alarm_density: float = 1e-3   # false alarms per m^2 of camera view per frame (track_calibration.py)
    object_density: float | None = None  # prior objects of a class per m^2 of the map; None: the server's
                                    # (the mission's object count over the map's free area)
    lookalike_factor: float = 0.25  # a look-alike's per-frame detection rate over an object's
                                    # (track_calibration.py); 0: no look-alike hypothesis
    alpha: float = 1e-3             # accepted probability that a false track is confirmed
    beta: float = 1e-2              # accepted probability that an object's track is deleted
    edge_margin: float = 0.1        # m: a frame counts as a miss only if the track is this far inside its FoV
                                    # (the pose estimate's error placing it; track_calibration.py: hits as often there)
    los_margin: float = 0.3         # m: the line of sight may end this short of the track (an object at a wall)
    los_width: float = 0.25         # m: the sight line is a band this wide (the difficulty rule's 0.25 m of
                                    # outline a detector needs); a grazing view into a slot is no look
    max_turn_rate: float = 0.6      # rad/s: frames taken turning faster are blurred (no miss counted), as a
                                    # camera's frames blur when it turns fast
    max_tracks: int = 500

    def __post_init__(self) -> None:
        if self.pose_std < 0:
            raise InputError(f"must be >= 0, got {self.pose_std}", key="pose_std")
        if self.object_density is not None and not self.object_density > 0:
            raise InputError(f"must be > 0, got {self.object_density}", key="object_density")
        for key in ("gate", "max_distance", "default_std", "p_detect_bin", "false_alarm_density"):
            if not getattr(self, key) > 0:
                raise InputError(f"must be > 0, got {getattr(self, key)}", key=key)
        for key in ("edge_margin", "los_margin", "los_width", "max_turn_rate"):
            if not getattr(self, key) >= 0:
                raise InputError(f"must be >= 0, got {getattr(self, key)}", key=key)
        for key in ("alpha", "beta"):
            if not 0 < getattr(self, key) < 0.5:
                raise InputError(f"must be in (0, 0.5), got {getattr(self, key)}", key=key)
        if not 0 <= self.lookalike_factor < 1:
            raise InputError(f"must be in [0, 1), got {self.lookalike_factor}", key="lookalike_factor")
        if not self.p_detect or not all(0 <= p < 1 for p in self.p_detect):
            raise InputError(f"must be a list of probabilities in [0, 1), got {self.p_detect}", key="p_detect")
        if not self.max_tracks >= 1:
            raise InputError(f"must be >= 1, got {self.max_tracks}", key="max_tracks")

    @classmethod
    def from_dict(cls, data: dict[str, Any] | None) -> TrackParams:
        """Build from a mapping; unknown keys raise InputError naming them."""
        return dataclass_from_mapping(cls, data, "tracks", error=InputError)

    @property
    def confirm_score(self) -> float:
        """ln((1 - beta) / alpha): the SPRT's upper threshold."""
        return math.log((1.0 - self.beta) / self.alpha)

    @property
    def delete_score(self) -> float:
        """ln(beta / (1 - alpha)): the SPRT's lower threshold."""
        return math.log(self.beta / (1.0 - self.alpha))

    def detect_probability(self, distance: float) -> float:
        """P_D at ``distance`` m from the camera: linear between the bins' centres, the first bin's value nearer
        than its centre, falling from the last bin's centre to 0 at its end (and 0 beyond)."""
        n, w = len(self.p_detect), self.p_detect_bin
        d = max(float(distance), 0.0)
        if d >= n * w:
            return 0.0
        xs = [(k + 0.5) * w for k in range(n)] + [n * w]
        return float(np.interp(d, xs, [*self.p_detect, 0.0]))


@dataclass
class ObjectTrack:
    """One object as the team believes it: class, filtered position and its variance, the evidence so far."""

    id: str
    label: str
    x: float
    y: float
    variance: float                 # m^2, of the mean position (per axis)
    first: Detection                # the detection that started it
    detections: int = 1
    misses: int = 0                 # frames that had it in view and gave it no detection
    clutter_score: float = 0.0      # log-likelihood ratio: object vs false alarms
    lookalike_score: float | None = None  # log-likelihood ratio: object vs a look-alike (None: not tested)
    first_seen: float = 0.0
    last_seen: float = 0.0
    confidence: float = 0.0         # the highest confidence of its detections
    robots: set[str] = field(default_factory=set)
    confirmed_at: float | None = None
    confirmed_by: str | None = None  # the robot whose detection confirmed it
    deleted_at: float | None = None  # when the test deleted it (the stamp of the frame that did)

    @property
    def confirmed(self) -> bool:
        return self.confirmed_at is not None

    @property
    def score(self) -> float:
        """The evidence that it is an object: the smaller log-likelihood ratio against either null hypothesis."""
        if self.lookalike_score is None:
            return self.clutter_score
        return min(self.clutter_score, self.lookalike_score)

    @property
    def std(self) -> float:
        """1-sigma of the position estimate (m)."""
        return math.sqrt(self.variance)


class ObjectTracks:
    """The team's object tracks: ``add`` folds one detection in, ``look`` one camera frame's misses.

    ``segments`` (N, 4) are the static map's walls that block a camera's view in ``look``; ``object_density``
    the prior density of objects when ``params`` give none.
    """

    def __init__(self, params: TrackParams | None = None, segments: Any = None, object_density: float | None = None):
        self.params = params or TrackParams()
        density = self.params.object_density if self.params.object_density is not None else object_density
        if density is None or not density > 0:
            raise InputError(f"object tracks need a prior object density > 0, got {density}", key="object_density")
        self.object_density = float(density)
        self._tracks: dict[str, ObjectTrack] = {}
        self._next = 1
        self.dropped = 0            # unconfirmed tracks dropped to keep the store bounded
        self.deleted = 0            # tracks deleted by the test (their evidence fell to delete_score)
        self._deleted: deque[ObjectTrack] = deque(maxlen=self.params.max_tracks)  # the latest, for the record
        segs = np.zeros((0, 4)) if segments is None else np.asarray(segments, dtype=float).reshape(-1, 4)
        self.segments = segs        # the static map's walls (N, 4): what blocks a camera's view
        self._caster = RayCaster(segs) if len(segs) else None

    def __len__(self) -> int:
        return len(self._tracks)

    def __contains__(self, track_id: object) -> bool:
        """Whether a track of that id is still kept (deleted and dropped ones are not)."""
        return track_id in self._tracks

    def get(self, track_id: str) -> ObjectTrack:
        try:
            return self._tracks[track_id]
        except KeyError:
            raise KeyError(f"no object track '{track_id}'") from None

    def tracks(self, label: str | None = None) -> list[ObjectTrack]:
        """Every track (of ``label`` when given), oldest first."""
        return [t for t in self._tracks.values() if label is None or t.label == label]

    def deleted_tracks(self) -> list[ObjectTrack]:
        """The latest ``max_tracks`` tracks the test deleted, in the order it deleted them (for the record)."""
        return list(self._deleted)

    def confirmed(self, label: str | None = None) -> list[ObjectTrack]:
        """Confirmed tracks (of ``label`` when given), in the order they were confirmed."""
        out = [t for t in self.tracks(label) if t.confirmed]
        return sorted(out, key=lambda t: (t.confirmed_at, t.id))

    def add(self, det: Detection) -> ObjectTrack:
        """Associate ``det`` with a track of its class (or start one), update the filter and the score."""
        p = self.params
        if det.position_std is not None and det.position_std > 0:
            var = det.position_std ** 2 + p.pose_std ** 2
        else:
            var = p.default_std ** 2
        pd = self._hit_probability(det)
        track, m2 = self._associate(det, var)
        if track is None:
            score = math.log(max(pd, 1e-9) * self.object_density / p.false_alarm_density)
            track = ObjectTrack(f"T{self._next}", det.label, float(det.x), float(det.y), var, det,
                                clutter_score=score, lookalike_score=self._lookalike_hit(),
                                first_seen=det.stamp, last_seen=det.stamp, confidence=float(det.confidence))
            self._next += 1
            self._tracks[track.id] = track
            self._bound()
        else:
            s = self._spread(track) + var
            track.clutter_score += math.log(max(pd, 1e-9) / (2.0 * math.pi * s * p.false_alarm_density)) - 0.5 * m2
            if track.lookalike_score is not None:
                track.lookalike_score += -math.log(p.lookalike_factor)
            w = 1.0 / track.variance + 1.0 / var
            track.x = (track.x / track.variance + det.x / var) / w
            track.y = (track.y / track.variance + det.y / var) / w
            track.variance = 1.0 / w
            track.detections += 1
            track.first_seen = min(track.first_seen, det.stamp)
            track.last_seen = max(track.last_seen, det.stamp)
            track.confidence = max(track.confidence, float(det.confidence))
        track.robots.add(det.robot)
        if not track.confirmed and track.score >= p.confirm_score:
            track.confirmed_at, track.confirmed_by = det.stamp, det.robot
        return track

    def look(self, fov: FoV, hit: set[str] | frozenset[str] = frozenset(),
             stamp: float | None = None, turn_rate: float = 0.0) -> list[ObjectTrack]:
        """One camera frame ``fov`` that gave no detection to the unconfirmed tracks it had in view (besides
        those in ``hit``): each adds ln(1 - P_D); returns the tracks this deleted (gone from the store). A frame
        taken turning faster than ``max_turn_rate`` (rad/s) is blurred and counts for none."""
        p = self.params
        cands = [t for t in self._tracks.values() if not t.confirmed and t.id not in hit]
        if not cands or fov.kind != "camera" or abs(turn_rate) > p.max_turn_rate:
            return []
        xy = np.array([[t.x, t.y] for t in cands])
        ox, oy = fov.origin
        dist = np.hypot(xy[:, 0] - ox, xy[:, 1] - oy)
        idx = np.flatnonzero(self.in_view(fov, xy))
        dead = []
        for k in idx:
            pd = p.detect_probability(float(dist[k]))
            if pd <= 0:
                continue
            t = cands[k]
            t.misses += 1
            t.clutter_score += math.log1p(-pd)
            if t.lookalike_score is not None:
                t.lookalike_score += math.log1p(-pd) - math.log1p(-p.lookalike_factor * pd)
            if t.score <= p.delete_score:
                del self._tracks[t.id]
                t.deleted_at = t.last_seen if stamp is None else float(stamp)
                self.deleted += 1
                self._deleted.append(t)
                dead.append(t)
        return dead

    def in_view(self, fov: FoV, xy: np.ndarray) -> np.ndarray:
        """Which (N, 2) points camera frame ``fov`` had in clear view: ``edge_margin`` inside it and a band
        ``los_width`` wide from the camera to each free of the static map (ending at most ``los_margin`` short)."""
        p = self.params
        xy = np.asarray(xy, dtype=float).reshape(-1, 2)
        ok = fov.contains(xy) & (_edge_distance(fov.polygon, xy) >= p.edge_margin)
        idx = np.flatnonzero(ok)
        if not len(idx) or self._caster is None:
            return ok
        ox, oy = fov.origin
        d = xy[idx] - (ox, oy)
        dist = np.hypot(d[:, 0], d[:, 1])
        side = np.stack([-d[:, 1], d[:, 0]], axis=1) / np.maximum(dist, 1e-9)[:, None] * (p.los_width / 2)
        ends = np.concatenate([xy[idx], xy[idx] - side, xy[idx] + side])   # the band's centre line and edges
        rng = np.hypot(ends[:, 0] - ox, ends[:, 1] - oy)
        reach, _ = self._caster.cast(ox, oy, np.arctan2(ends[:, 1] - oy, ends[:, 0] - ox), 0.0,
                                     float(rng.max()) + 1e-6)
        clear = np.all((reach >= rng - p.los_margin).reshape(3, -1), axis=0)
        ok[idx] = clear
        return ok

    def _lookalike_hit(self) -> float | None:
        """A detection's log-likelihood ratio object vs look-alike: ln(1 / factor) (None: not tested)."""
        f = self.params.lookalike_factor
        return -math.log(f) if f > 0 else None

    def _hit_probability(self, det: Detection) -> float:
        """P_D of the frame that gave ``det``: at its range, else the table's best bin."""
        p = self.params
        if det.range is not None:
            return p.detect_probability(float(det.range))
        return max(p.p_detect)

    def _associate(self, det: Detection, var: float) -> tuple[ObjectTrack | None, float]:
        p = self.params
        best, best_m = None, p.gate * p.gate
        for t in self._tracks.values():
            if t.label != det.label:
                continue
            d2 = (t.x - det.x) ** 2 + (t.y - det.y) ** 2
            if d2 > p.max_distance ** 2:
                continue
            m = d2 / (self._spread(t) + var)
            if m <= best_m:
                best, best_m = t, m
        return best, best_m

    def _spread(self, track: ObjectTrack) -> float:
        """A track's position variance as a new detection is weighed against it: the filter's, but never below
        the pose estimate's ``pose_std`` squared, as a robot's drift is common to all its detections (averaging
        them does not remove it) and a later detection comes through another pose error."""
        return max(track.variance, self.params.pose_std ** 2)

    def _bound(self) -> None:
        excess = len(self._tracks) - self.params.max_tracks
        if excess <= 0:
            return
        spare = sorted((t for t in self._tracks.values() if not t.confirmed),
                       key=lambda t: (t.last_seen, t.detections))
        for t in spare[:excess]:
            del self._tracks[t.id]
            self.dropped += 1


def _edge_distance(polygon: np.ndarray, pts: np.ndarray) -> np.ndarray:
    """Distance of each (N, 2) point to the nearest edge of ``polygon`` (M, 2)."""
    out = np.full(len(pts), np.inf)
    poly = np.asarray(polygon, dtype=float)
    for i in range(len(poly)):
        a, b = poly[i], poly[(i + 1) % len(poly)]
        ab = b - a
        u = np.clip(((pts - a) @ ab) / max(float(ab @ ab), 1e-12), 0.0, 1.0)
        out = np.minimum(out, np.hypot(*(pts - (a + u[:, None] * ab)).T))
    return out
