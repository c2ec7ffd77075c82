"""Inspection regions (paper section II-B.3): STFs pooled and filtered into places the camera should see.

Per classified scan: (1) pool the STFs within ``max_range`` of the sensor (farther ones suffer most from
heading drift, and will be seen again closer) on a grid of ``pool_radius`` (one point per cell, with its
count), leaving out those on a teammate's body (``teammate_radius`` around the other robots' positions);
(2) the paper's drift filter: drop pooled STFs within ``ltf_distance`` of an LTF *point*, the LTFs of this
scan and of the ``ltf_scans`` - 1 scans before it (closer than ``ltf_distance``, as a KD-tree query bounded by
it finds them). A pose error turns wall points
into STFs next to the wall's LTFs (of this scan, or of a recent one when this one lost the whole wall),
while an unmapped object's points lie next to LTFs only where it touches a wall; ``use_expected`` also
counts the scan's expected map returns (ray cast) as LTFs, which measures to whole map lines instead and
hides objects standing near furniture; (3) drop those inside camera-seen cells.

What remains feeds persistent regions: each pooled point joins the nearest live region within
``association_radius`` or starts a new one. A region is offered once its ``support`` (STF points
pooled into it) reaches ``min_support``; it becomes ``inspected`` once a camera has seen its cell, and
``expired`` when no STF supported it for ``expiry_time`` seconds. Ids carry the tracker's
``id_prefix`` so the trackers of several robots merge into one team registry (``merge``).
"""

from __future__ import annotations

import enum
import math
from collections import deque
from collections.abc import Callable, Iterable
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numba import njit

from ..dataclass_mapping import dataclass_from_mapping
from ..errors import InputError
from ..team.viewpoints import nearest_region, priority_waypoint
from .feature_classifier import LTF, STF, Classification


class RegionState(enum.StrEnum):
    """Life cycle of a region: open (offered), claimed by a robot, inspected by a camera, or expired."""

    OPEN = "open"
    CLAIMED = "claimed"
    INSPECTED = "inspected"
    EXPIRED = "expired"


LIVE_STATES = (RegionState.OPEN, RegionState.CLAIMED)
# when fusing copies of one region, the more final state wins
_STATE_RANK = {RegionState.EXPIRED: 0, RegionState.OPEN: 1, RegionState.CLAIMED: 2, RegionState.INSPECTED: 3}


@dataclass
class InspectionRegion:
    """A place an unmapped object may be: position (support-weighted mean of its STFs), support count,
    first / last seen times, state, the robot that claimed it, and whether a viewpoint exists."""

    id: str
    x: float
    y: float
    support: int
    first_seen: float
    last_seen: float
    state: RegionState = RegionState.OPEN
    claimed_by: str | None = None
    no_viewpoint: bool = False
    sources: set[str] = field(default_factory=set)

    @property
    def xy(self) -> np.ndarray:
        return np.array([self.x, self.y])

    @property
    def live(self) -> bool:
        return self.state in LIVE_STATES


@dataclass
class RegionParams:
    """Pooling and filtering distances (m), support needed to offer a region, and expiry (s)."""

    pool_radius: float = 0.2
    # pooled STFs this close to an LTF point are drift (paper II-B.3). Measured on the apartment bench subset
    # (9 live trials): the scan-aligned poses are off by < 1.4 cm in 99.9% of scans; the drift STFs left come
    # from the rare misaligned scans, 0.2-0.4 m off, which no distance that keeps objects near furniture
    # removes (0.05 -> 0.2 m drops 150 -> 142 of them); an object's own edge points next to a wall are LTFs,
    # so a larger distance also hides a suitcase in a 0.54 m slot. Unaligned 10-20 cm drift needs 0.25 m.
    ltf_distance: float = 0.1
    ltf_scans: int = 5              # the LTF points of this many latest scans (this one included) count
    use_expected: bool = False      # also count the expected map returns as LTFs (distance to map lines)
    max_range: float = 6.0          # STFs farther from the sensor are left for a closer look (drift grows with range)
    teammate_radius: float = 0.6    # STFs this close to a teammate's position are its body, not an object
    association_radius: float = 0.6
    min_support: int = 3
    expiry_time: float = 60.0
    max_regions: int = 400          # regions kept; beyond it the finished go first, then the least supported open

    def __post_init__(self) -> None:
        for key in ("pool_radius", "association_radius", "expiry_time", "max_range"):
            if not getattr(self, key) > 0:
                raise InputError(f"must be > 0, got {getattr(self, key)}", key=key)
        for key in ("ltf_distance", "teammate_radius"):
            if getattr(self, key) < 0:
                raise InputError(f"must be >= 0, got {getattr(self, key)}", key=key)
        if int(self.ltf_scans) != self.ltf_scans or self.ltf_scans < 1:
            raise InputError(f"must be an integer >= 1, got {self.ltf_scans}", key="ltf_scans")
        self.ltf_scans = int(self.ltf_scans)
        for key in ("min_support", "max_regions"):
            if int(getattr(self, key)) != getattr(self, key) or getattr(self, key) < 1:
                raise InputError(f"must be an integer >= 1, got {getattr(self, key)}", key=key)
            setattr(self, key, int(getattr(self, key)))

    @classmethod
    def from_dict(cls, data: dict[str, Any] | None, where: str | None = None) -> RegionParams:
        """Build from a YAML mapping; unknown keys raise InputError naming them (and ``where``)."""
        return dataclass_from_mapping(cls, data, "inspection region", error=InputError, where=where)


CameraSeenFn = Callable[[np.ndarray], np.ndarray]


def pool_points(points: np.ndarray, radius: float) -> tuple[np.ndarray, np.ndarray]:
    """Pooling operator: one centroid per ``radius``-sized grid cell, and how many points it stands for."""
    if len(points) == 0:
        return np.zeros((0, 2)), np.zeros(0, dtype=np.int64)
    cells = np.floor(points / radius).astype(np.int64)
    keys = (cells[:, 0] << 32) + (cells[:, 1] & 0xFFFFFFFF)  # one int64 per cell
    _, inverse, counts = np.unique(keys, return_inverse=True, return_counts=True)
    sums = np.zeros((len(counts), 2))
    np.add.at(sums, inverse, points)
    return sums / counts[:, None], counts


@njit(cache=True)
def _mark_within(queries: np.ndarray, points: np.ndarray, r2: float, inclusive: bool, out: np.ndarray) -> None:
    """Set ``out[i]`` for each query not yet marked that has a point at squared distance below ``r2`` (or equal
    to it, ``inclusive``); brute force with early exit."""
    for i in range(queries.shape[0]):
        if out[i]:
            continue
        qx, qy = queries[i, 0], queries[i, 1]
        for j in range(points.shape[0]):
            dx, dy = qx - points[j, 0], qy - points[j, 1]
            d2 = dx * dx + dy * dy
            if d2 < r2 or (inclusive and d2 == r2):
                out[i] = True
                break


class RegionBuckets:
    """Region ids by the grid cell (side ``cell`` m) their position falls in: the candidates within ``cell``
    of a point are those of its cell and the eight around it, in order of creation."""

    def __init__(self, cell: float):
        self.cell = float(cell)
        self._cells: dict[tuple[int, int], list[str]] = {}
        self._where: dict[str, tuple[int, int]] = {}
        self._order: dict[str, int] = {}
        self._created = 0

    def __len__(self) -> int:
        return len(self._where)

    def _key(self, x: float, y: float) -> tuple[int, int]:
        return math.floor(x / self.cell), math.floor(y / self.cell)

    def put(self, rid: str, x: float, y: float) -> None:
        """Add ``rid`` at (x, y), or move it there."""
        key = self._key(x, y)
        old = self._where.get(rid)
        if old == key:
            return
        if old is None:
            self._order[rid] = self._created
            self._created += 1
        else:
            self._take(rid, old)
        self._cells.setdefault(key, []).append(rid)
        self._where[rid] = key

    def drop(self, rid: str) -> None:
        self._take(rid, self._where.pop(rid))
        del self._order[rid]

    def _take(self, rid: str, key: tuple[int, int]) -> None:
        ids = self._cells[key]
        ids.remove(rid)
        if not ids:
            del self._cells[key]

    def near(self, x: float, y: float) -> list[str]:
        """Ids of every region that may lie within ``cell`` of (x, y), in order of creation."""
        kx, ky = self._key(x, y)
        ids = [rid for dx in (-1, 0, 1) for dy in (-1, 0, 1) for rid in self._cells.get((kx + dx, ky + dy), ())]
        return sorted(ids, key=self._order.__getitem__)


class RegionTracker:
    """Region tracker: feed it classified scans (``update``) or other trackers' regions (``merge``).

    At most ``params.max_regions`` regions are kept (``prune``), so a long mission in a cluttered map costs
    the same per scan as a short one."""

    def __init__(self, params: RegionParams | None = None, id_prefix: str = "r"):
        self.params = params or RegionParams()
        self.id_prefix = id_prefix
        self._regions: dict[str, InspectionRegion] = {}
        self._next = 0
        self._alias: dict[str, str] = {}             # source region id -> our region id
        self._source_support: dict[str, int] = {}    # latest support reported by each source region
        # LTF points (K, 2) of each recent scan
        self._recent_ltf: deque[np.ndarray] = deque(maxlen=self.params.ltf_scans)
        # slightly wider than the association radius, so rounding never hides a region in a farther cell
        self._buckets = RegionBuckets(self.params.association_radius * 1.001)

    # ------------------------------------------------------------------ access
    @property
    def regions(self) -> list[InspectionRegion]:
        """Every region kept (at most ``max_regions``), in id order of creation."""
        return list(self._regions.values())

    def get(self, region_id: str) -> InspectionRegion:
        if region_id in self._alias:
            region_id = self._alias[region_id]
        return self._regions[region_id]

    def offered(self) -> list[InspectionRegion]:
        """Live regions with enough support (open or claimed), the ones waypoints may be made for."""
        return [r for r in self._regions.values() if r.live and r.support >= self.params.min_support]

    def open_regions(self) -> list[InspectionRegion]:
        """Offered regions nobody has claimed and that have a viewpoint."""
        return [r for r in self.offered() if r.state is RegionState.OPEN and not r.no_viewpoint]

    # ------------------------------------------------------------------ state changes
    def claim(self, region_id: str, robot: str) -> InspectionRegion:
        r = self.get(region_id)
        if r.state is RegionState.CLAIMED and r.claimed_by != robot:
            raise ValueError(f"region {r.id} already claimed by {r.claimed_by}")
        if r.live:
            r.state, r.claimed_by = RegionState.CLAIMED, robot
        return r

    def release(self, region_id: str) -> InspectionRegion:
        r = self.get(region_id)
        if r.state is RegionState.CLAIMED:
            r.state, r.claimed_by = RegionState.OPEN, None
        return r

    def release_all(self, robot: str) -> list[InspectionRegion]:
        """Release every region ``robot`` claimed (e.g. when it failed)."""
        return [self.release(r.id) for r in self._regions.values() if r.claimed_by == robot]

    def mark_inspected(self, region_id: str) -> InspectionRegion:
        r = self.get(region_id)
        r.state, r.claimed_by = RegionState.INSPECTED, None
        return r

    # ------------------------------------------------------------------ the per-scan update
    def update(self, classification: Classification, camera_seen_fn: CameraSeenFn | None, now: float,
               teammates: np.ndarray | None = None) -> list[InspectionRegion]:
        """Pool and filter this scan's STFs, grow or start regions, retire inspected and stale ones.

        ``camera_seen_fn(xy (N, 2)) -> bool (N,)`` tells which points a camera has already seen (for
        example SearchMap.camera_seen_at). ``teammates`` (M, 2) are where the other robots are: their
        bodies are unmapped and often still, so STFs within ``teammate_radius`` of them are dropped.
        Returns the offered regions."""
        p = self.params
        stf = classification.of(STF)
        if len(stf) and math.isfinite(p.max_range):
            pose = classification.pose
            stf = stf[np.hypot(stf[:, 0] - pose.x, stf[:, 1] - pose.y) <= p.max_range]
        if len(stf) and teammates is not None and len(teammates) and p.teammate_radius > 0:
            mates = np.ascontiguousarray(np.asarray(teammates, dtype=np.float64).reshape(-1, 2))
            on_mate = np.zeros(len(stf), dtype=np.bool_)
            _mark_within(np.ascontiguousarray(stf), mates, p.teammate_radius * p.teammate_radius, True, on_mate)
            stf = stf[~on_mate]
        pooled, counts = pool_points(stf, p.pool_radius)
        ltf = classification.of(LTF)
        expected = getattr(classification, "expected", None)
        if p.use_expected and expected is not None:
            ltf = np.vstack([ltf, expected[np.isfinite(expected[:, 0])]])
        self._recent_ltf.append(np.ascontiguousarray(ltf, dtype=np.float64))
        if len(pooled) and p.ltf_distance > 0:
            near = self.near_ltf(pooled)
            pooled, counts = pooled[~near], counts[~near]
        if len(pooled) and camera_seen_fn is not None:
            keep = ~np.asarray(camera_seen_fn(pooled), dtype=bool)
            pooled, counts = pooled[keep], counts[keep]
        for xy, n in zip(pooled, counts):
            self._add_support(float(xy[0]), float(xy[1]), int(n), now)
        self.retire(camera_seen_fn, now)
        self.prune()
        return self.offered()

    def near_ltf(self, xy: np.ndarray) -> np.ndarray:
        """Whether each (N, 2) point lies within ``ltf_distance`` of an LTF point of the recent scans.

        Within means a squared distance below ltf_distance^2, the test of a cKDTree query bounded by
        ltf_distance (whose sqrt then never exceeds it), by brute force: a few pooled points against a few
        thousand LTFs."""
        out = np.zeros(len(xy), dtype=bool)
        if not len(xy):
            return out
        q = np.ascontiguousarray(np.asarray(xy, dtype=np.float64))
        r = self.params.ltf_distance
        for ltf in self._recent_ltf:
            if len(ltf):
                _mark_within(q, ltf, r * r, False, out)
        return out

    def prune(self) -> list[str]:
        """Drop regions beyond ``max_regions``: inspected first, then expired (least recently seen first), then
        the open ones with the least support (oldest first); claimed regions stay. Returns the dropped ids."""
        excess = len(self._regions) - self.params.max_regions
        if excess <= 0:
            return []
        rank = {RegionState.INSPECTED: 0, RegionState.EXPIRED: 1, RegionState.OPEN: 2}
        order = sorted((r for r in self._regions.values() if r.state in rank),
                       key=lambda r: (rank[r.state], r.support if r.state is RegionState.OPEN else 0, r.last_seen))
        gone = [r.id for r in order[:excess]]
        dropped = set(gone)
        for rid in gone:
            del self._regions[rid]
            self._buckets.drop(rid)
        for src in [s for s, rid in self._alias.items() if rid in dropped]:
            del self._alias[src]
            self._source_support.pop(src, None)
        return gone

    def retire(self, camera_seen_fn: CameraSeenFn | None, now: float) -> None:
        """Mark live regions seen by a camera as inspected and open ones without support lately as expired."""
        live = [r for r in self._regions.values() if r.live]
        if live and camera_seen_fn is not None:
            seen = np.asarray(camera_seen_fn(np.array([[r.x, r.y] for r in live])), dtype=bool)
            for r, s in zip(live, seen):
                if s:
                    r.state, r.claimed_by = RegionState.INSPECTED, None
        for r in live:
            if r.state is RegionState.OPEN and now - r.last_seen > self.params.expiry_time:
                r.state = RegionState.EXPIRED

    def _nearest(self, x: float, y: float, states: Iterable[RegionState]) -> InspectionRegion | None:
        """The region in one of ``states`` nearest (x, y) within ``association_radius`` (the latest made on a tie)."""
        states = tuple(states)
        best, best_d = None, self.params.association_radius
        for rid in self._buckets.near(x, y):
            r = self._regions[rid]
            if r.state in states:
                d = math.hypot(r.x - x, r.y - y)
                if d <= best_d:
                    best, best_d = r, d
        return best

    def _add_support(self, x: float, y: float, n: int, now: float) -> InspectionRegion:
        r = self._nearest(x, y, LIVE_STATES) or self._nearest(x, y, (RegionState.EXPIRED,))
        if r is None:
            r = InspectionRegion(f"{self.id_prefix}{self._next}", x, y, 0, now, now)
            self._next += 1
            self._regions[r.id] = r
        elif r.state is RegionState.EXPIRED:
            r.state = RegionState.OPEN
        total = r.support + n
        r.x += (x - r.x) * n / total
        r.y += (y - r.y) * n / total
        r.support = total
        r.last_seen = max(r.last_seen, now)
        self._buckets.put(r.id, r.x, r.y)
        return r

    # ------------------------------------------------------------------ team registry
    def merge(self, regions: Iterable[InspectionRegion]) -> dict[str, str]:
        """Fuse regions reported by other trackers (their ids must differ from ours: use prefixes).

        A source region is matched once, to our nearest region within ``association_radius`` (or a new
        one), and keeps that match; re-merging it replaces its previous support instead of adding it
        again. The more final state wins (inspected > claimed > open > expired). Returns the mapping
        source id -> our id."""
        out: dict[str, str] = {}
        for src in regions:
            target = self._regions.get(self._alias.get(src.id, ""))
            if target is None:
                target = self._nearest(src.x, src.y, LIVE_STATES) or self._nearest(src.x, src.y, _STATE_RANK)
            if target is None:
                target = InspectionRegion(f"{self.id_prefix}{self._next}", src.x, src.y, 0,
                                          src.first_seen, src.last_seen)
                self._next += 1
                self._regions[target.id] = target
                self._buckets.put(target.id, target.x, target.y)
            self._alias[src.id] = target.id
            target.sources.add(src.id)
            old = self._source_support.get(src.id, 0)
            added = src.support - old
            self._source_support[src.id] = src.support
            if added > 0:
                total = target.support + added
                target.x += (src.x - target.x) * added / total
                target.y += (src.y - target.y) * added / total
                target.support = total
                self._buckets.put(target.id, target.x, target.y)
            target.first_seen = min(target.first_seen, src.first_seen)
            target.last_seen = max(target.last_seen, src.last_seen)
            if _STATE_RANK[RegionState(src.state)] > _STATE_RANK[target.state]:
                target.state, target.claimed_by = RegionState(src.state), src.claimed_by
            out[src.id] = target.id
        self.prune()
        return out

    # ------------------------------------------------------------------ selection helpers
    def nearest_region(self, robot_xy, navgrid, camera, segments, **kwargs):
        """The open region nearest by path for a robot, with its priority waypoint (region_selection)."""
        return nearest_region(self.open_regions(), robot_xy, navgrid, camera, segments, **kwargs)

    def priority_waypoint(self, region, navgrid, camera, segments, **kwargs):
        return priority_waypoint(region, navgrid, camera, segments, **kwargs)
