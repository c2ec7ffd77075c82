"""The team's inspection-region registry, kept by the search server.

Each robot's LIVE tracker (live_bt.perception.region_tracker) reports its own regions; the registry merges
them into team regions (one per place, however many robots saw it), hands each open region to at
most one robot at a time (a claimed region is not offered to another), and removes regions that a
camera has already seen (the paper's last filtering step, sec. II-B).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterable, Iterator
from dataclasses import dataclass, field
from typing import Final, Literal

import numpy as np

from ..dataclass_mapping import dataclass_from_mapping
from .port import RegionSighting

TeamRegionState = Literal["open", "claimed", "inspected", "expired", "no_viewpoint"]
OPEN: Final = "open"
CLAIMED: Final = "claimed"
INSPECTED: Final = "inspected"
EXPIRED: Final = "expired"
NO_VIEWPOINT: Final = "no_viewpoint"
STATES: tuple[TeamRegionState, ...] = (OPEN, CLAIMED, INSPECTED, EXPIRED, NO_VIEWPOINT)


@dataclass
class TeamRegion:
    """A place worth a look, merged over robots: the fields of a tracker's InspectionRegion, with the
    states of the registry (the tracker's plus no_viewpoint) and ``sources`` as (robot, tracker region id)
    pairs, plus the claim's time and how many claims were released without an inspection."""

    id: str
    x: float
    y: float
    support: int
    first_seen: float
    last_seen: float
    state: TeamRegionState = OPEN
    claimed_by: str | None = None
    no_viewpoint: bool = False
    sources: set[tuple[str, str]] = field(default_factory=set)
    claimed_at: float | None = None
    attempts: int = 0

    @property
    def available(self) -> bool:
        """Open and unclaimed: may be offered."""
        return self.state == OPEN and self.claimed_by is None


@dataclass
class RegistryParams:
    """merge_radius: tracker regions closer than this are one team region (m); max_attempts: claims released
    uninspected before a region is given up (marked no_viewpoint); max_regions: team regions kept (beyond it
    the finished go first, then the least supported open ones)."""

    merge_radius: float = 0.6
    max_attempts: int = 2
    max_regions: int = 400

    @classmethod
    def from_dict(cls, data: dict | None) -> RegistryParams:
        return dataclass_from_mapping(cls, data, "region registry")


class RegionRegistry:
    """Team regions merged from every robot's tracker, with claims; at most ``params.max_regions`` kept."""

    def __init__(self, params: RegistryParams | None = None):
        self.params = params or RegistryParams()
        self._regions: dict[str, TeamRegion] = {}
        self._by_source: dict[tuple[str, str], str] = {}
        self._source_state: dict[tuple[str, str], str] = {}
        self._next = 1

    # -- queries -------------------------------------------------------------------------------
    def __len__(self) -> int:
        return len(self._regions)

    def __iter__(self) -> Iterator[TeamRegion]:
        return iter(self._regions.values())

    def get(self, region_id: str) -> TeamRegion:
        try:
            return self._regions[region_id]
        except KeyError:
            raise KeyError(f"no inspection region '{region_id}' in the team registry") from None

    def all(self) -> list[TeamRegion]:
        return list(self._regions.values())

    def available(self) -> list[TeamRegion]:
        """Open, unclaimed regions (what may be offered)."""
        return [r for r in self._regions.values() if r.available]

    def team_id(self, robot: str, source_id: str) -> str | None:
        """The team region that ``robot``'s region ``source_id`` was merged into (None: never merged, or dropped)."""
        return self._by_source.get((robot, source_id))

    def claimed_by(self, robot: str) -> list[TeamRegion]:
        return [r for r in self._regions.values() if r.claimed_by == robot]

    # -- updates from robots ------------------------------------------------------------------
    def merge(self, robot: str, regions: Iterable[RegionSighting], now: float) -> None:
        """Fold one robot's tracker regions into the team registry."""
        for reg in regions:
            key = (robot, str(reg.id))
            state = str(reg.state or OPEN)
            support = int(reg.support or 1)
            first = float(reg.first_seen)
            last = float(reg.last_seen)
            team_id = self._by_source.get(key)
            if team_id is None:
                if state in (EXPIRED, INSPECTED):
                    continue  # nothing new to offer
                team_id = self._nearest_live(reg.x, reg.y)
                if team_id is None:
                    team_id = f"R{self._next}"
                    self._next += 1
                    self._regions[team_id] = TeamRegion(team_id, float(reg.x), float(reg.y), support, first, last)
                self._by_source[key] = team_id
                self._regions[team_id].sources.add(key)
            team = self._regions[team_id]
            if support >= team.support:
                team.x, team.y = float(reg.x), float(reg.y)
            team.support = max(team.support, support)
            team.first_seen = min(team.first_seen, first)
            team.last_seen = max(team.last_seen, last)
            if state == INSPECTED and team.state in (OPEN, CLAIMED):
                team.state = INSPECTED
            elif state == EXPIRED and team.state == OPEN and team.claimed_by is None:
                team.sources.discard(key)
                if not any(self._source_alive(s) for s in team.sources):
                    team.state = EXPIRED
            self._source_state[key] = state
        self.prune()

    def prune(self) -> list[str]:
        """Drop team regions beyond ``max_regions``: inspected, then expired, then no_viewpoint ones (least
        recently seen first), then open unclaimed ones with the least support; returns the dropped ids."""
        excess = len(self._regions) - self.params.max_regions
        if excess <= 0:
            return []
        rank = {INSPECTED: 0, EXPIRED: 1, NO_VIEWPOINT: 2, OPEN: 3}
        order = sorted((r for r in self._regions.values() if r.state in rank and r.claimed_by is None),
                       key=lambda r: (rank[r.state], r.support if r.state == OPEN else 0, r.last_seen))
        gone = {r.id for r in order[:excess]}
        for rid in gone:
            del self._regions[rid]
        for key in [k for k, rid in self._by_source.items() if rid in gone]:
            del self._by_source[key]
            self._source_state.pop(key, None)
        return sorted(gone)

    def _source_alive(self, key: tuple[str, str]) -> bool:
        return self._source_state.get(key, OPEN) not in (EXPIRED, INSPECTED)

    def _nearest_live(self, x: float, y: float) -> str | None:
        best, best_d = None, self.params.merge_radius
        for r in self._regions.values():
            if r.state in (EXPIRED, INSPECTED, NO_VIEWPOINT):
                continue
            d = math.hypot(r.x - x, r.y - y)
            if d <= best_d:
                best, best_d = r.id, d
        return best

    def prune_seen(self, camera_seen: Callable[[np.ndarray], np.ndarray]) -> list[str]:
        """Mark open regions whose position a camera has seen as inspected; returns their ids.

        ``camera_seen(xy (N, 2)) -> bool (N,)``, e.g. a lookup in the search map's camera layer.
        Claimed regions are marked too (the claimant's visit succeeded), and their claim is dropped.
        """
        live = [r for r in self._regions.values() if r.state in (OPEN, CLAIMED, NO_VIEWPOINT)]
        if not live:
            return []
        seen = np.asarray(camera_seen(np.array([[r.x, r.y] for r in live], dtype=float)), dtype=bool)
        out = []
        for r, s in zip(live, seen):
            if s:
                r.state, r.claimed_by = INSPECTED, None
                out.append(r.id)
        return out

    # -- claims ---------------------------------------------------------------------------------
    def claim(self, region_id: str, robot: str, now: float) -> TeamRegion:
        """Give an available region to ``robot``; a region claimed by another robot is refused."""
        r = self.get(region_id)
        if not r.available and r.claimed_by != robot:
            raise ValueError(f"region {region_id} is not available (state {r.state}, claimed by {r.claimed_by})")
        r.state, r.claimed_by, r.claimed_at = CLAIMED, robot, now
        return r

    def release(self, region_id: str, robot: str, inspected: bool, halted: bool = False) -> TeamRegion:
        """Return a claim: inspected -> done; otherwise open again, given up after max_attempts; a claim
        ``halted`` by its holder's tree (a yield, a branch of higher priority) is open again and no attempt."""
        r = self.get(region_id)
        if r.claimed_by not in (robot, None):
            raise ValueError(f"region {region_id} is claimed by {r.claimed_by}, not {robot}")
        r.claimed_by = None
        if inspected:
            r.state = INSPECTED
        elif r.state == CLAIMED:
            if not halted:
                r.attempts += 1
            r.state = NO_VIEWPOINT if r.attempts >= self.params.max_attempts else OPEN
        return r

    def release_all(self, robot: str) -> list[str]:
        """Drop every claim of ``robot`` (it failed): its regions are open for the others."""
        out = []
        for r in self.claimed_by(robot):
            r.claimed_by = None
            if r.state == CLAIMED:
                r.state = OPEN
            out.append(r.id)
        return out

    def mark_no_viewpoint(self, region_id: str) -> None:
        """No pose can see this region: never offer it."""
        r = self.get(region_id)
        r.state, r.claimed_by = NO_VIEWPOINT, None

    def counts(self) -> dict[str, int]:
        """How many regions are in each state."""
        out: dict[str, int] = dict.fromkeys(STATES, 0)
        for r in self._regions.values():
            out[r.state] += 1
        return out
