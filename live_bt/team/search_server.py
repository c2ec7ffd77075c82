"""The central search server (paper sec. III): team search map, global plans, region registry, object tracks.

Every robot sends its pose and sensor FoVs each localization step; the server updates the one
Bayesian search map of the team (sec. II-A), merges the robots' inspection regions into a registry
(a region claimed by one robot is not offered to another), associates the team's detections into object
tracks (object_tracks.py; one track per object however many robots see it; each camera FoV is one frame
whose misses count against the unconfirmed tracks it had in view), and ends the mission when
``object_count`` tracks of ``object_class`` are confirmed. It never knows the world's true targets: what
it looks for comes from the mission. Unconfirmed tracks are offered for a second look (``offer_track``)
through a registry of their own, claimed as regions are. It also watches the robots: a robot
whose navigation failed or whose heartbeat stopped is marked failed, its claims are released and,
with ``reallocate_on_failure``, the survivors are replanned over the work not yet observed.

It implements ``ServerPort`` (port.py), the interface robots call, so in process a robot calls it
directly; the ROS 2 layer serves it to robot processes whose RemoteServer implements the same port.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from difflib import get_close_matches
from typing import Any

import numpy as np
from numpy.typing import NDArray

from ..clock import Clock
from ..coverage import SETTINGS, RobotPlan, RobotSpec, TeamPlan, plan_coverage, replan_coverage
from ..dataclass_mapping import dataclass_from_mapping
from ..detection import Detection
from ..errors import InputError
from ..fov import FoV
from ..geometry import Pose2D
from ..maps.convert import rasterize
from ..maps.navgrid import NavGrid
from ..maps.occupancy import OccupancyGrid
from ..robot import FailureReason, PoseEstimate
from ..world.model import World
from .object_tracks import ObjectTrack, ObjectTracks, TrackParams
from .port import PriorityWaypoint, RegionSighting
from .region_registry import INSPECTED, OPEN, RegionRegistry, RegistryParams, TeamRegion
from .search_map import SearchMap, SearchMapParams
from .seen_area import area_seen, planned_layer
from .viewpoints import ViewCache, priority_waypoint

VERIFY_SOURCE = "tracks"    # the one "robot" reporting to the verify registry: the server's own object tracks


@dataclass
class ServerConfig:
    """What the server needs from the mission: planner setting, LIVE on/off, failure handling, map params.

    ``search_map`` is passed to SearchMap (its params mapping), ``regions`` to the registry
    (RegistryParams), ``viewpoint`` to the priority-waypoint search (standoff etc.), ``tracks`` to the object
    tracks (TrackParams). ``object_class`` / ``object_count``: what the mission looks for.
    """

    setting: str = "lidar_cpp"
    live: bool = False
    reallocate_on_failure: bool = False
    heartbeat_timeout: float = 5.0
    grid_resolution: float = 0.1
    search_map: dict[str, Any] = field(default_factory=dict)
    regions: dict[str, Any] = field(default_factory=dict)
    viewpoint: dict[str, Any] = field(default_factory=dict)
    inflation: float | None = None     # navigation-grid inflation; default: the largest footprint radius
    tracks: dict[str, Any] = field(default_factory=dict)
    object_class: str = "suitcase"
    object_count: int = 1
    verify_after: float = 5.0          # s an unconfirmed track goes unseen before it is offered for a second look
    verify_claims: int = 3             # claims of a track that end with it undecided (not reached, halted, or
                                       # looked at without the test deciding) before it is no longer offered
    plan_seed: int = 0
    distance_reuse: float = 0.5        # a robot's path-distance field is reused while it stays within this (m)
    region_reach: float = 1.0          # a region's path distance is that of the nearest free cell within this (m)
    offer_candidates: int = 16         # an offer tries the regions nearest by path, at most this many

    def __post_init__(self) -> None:
        if self.setting not in SETTINGS:
            close = get_close_matches(str(self.setting), SETTINGS, n=1)
            hint = f"; did you mean '{close[0]}'?" if close else ""
            raise InputError(f"unknown planner setting '{self.setting}', expected one of {list(SETTINGS)}{hint}",
                             key="setting")
        if self.heartbeat_timeout <= 0:
            raise InputError("heartbeat_timeout must be > 0", key="heartbeat_timeout")
        if self.grid_resolution <= 0:
            raise InputError("grid_resolution must be > 0", key="grid_resolution")
        if self.offer_candidates < 1:
            raise InputError("offer_candidates must be >= 1", key="offer_candidates")
        if self.object_count < 1:
            raise InputError("object_count must be >= 1", key="object_count")
        if self.verify_after < 0:
            raise InputError("verify_after must be >= 0", key="verify_after")
        if self.verify_claims < 1:
            raise InputError("verify_claims must be >= 1", key="verify_claims")

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> ServerConfig:
        """Build from a mapping; unknown keys raise InputError naming them."""
        return dataclass_from_mapping(cls, data, "server", error=InputError)


@dataclass
class RobotRecord:
    """What the server knows about one robot."""

    name: str
    spec: RobotSpec
    last_heard: float
    pose: Pose2D
    failed: bool = False
    reason: FailureReason | None = None
    failed_at: float | None = None


class SearchServer:
    """Central server of the team; see the module docstring. Robot names come from ``team`` specs."""

    def __init__(self, world: World, team: list[RobotSpec], config: ServerConfig, clock: Clock):
        if not team:
            raise InputError("the team is empty", key="team")
        names = [s.name for s in team]
        if len(set(names)) != len(names):
            raise InputError(f"robot named twice in the team: {names}", key="team")
        self.world = world
        self.config = config
        self.clock = clock
        self.team = list(team)
        self.grid = _static_grid(world, config.grid_resolution)
        self.segments = np.asarray(world.map.segments, dtype=float).reshape(-1, 4)
        self.search_map = _make_search_map(self.grid, config.search_map, self.segments)
        inflation = config.inflation if config.inflation is not None else max(s.footprint_radius for s in team)
        self.navgrid = NavGrid(self.grid, inflation)
        self.registry = RegionRegistry(RegistryParams.from_dict(config.regions))
        self._viewpoint = dict(config.viewpoint)
        free_area = float(np.count_nonzero(self.grid.free)) * self.grid.resolution ** 2
        self.tracks = ObjectTracks(TrackParams.from_dict(config.tracks), self.segments,
                                   object_density=config.object_count / max(free_area, 1.0))
        # unconfirmed tracks to look at again: claimed as regions are; one entry per track (never merged)
        self.verify = RegionRegistry(RegistryParams(merge_radius=0.0, max_attempts=config.verify_claims,
                                                    max_regions=self.tracks.params.max_tracks))
        now = clock.now()
        self.robots = {s.name: RobotRecord(s.name, s, now, s.start) for s in team}
        self._plans: dict[str, RobotPlan] = {}
        self._versions: dict[str, int] = dict.fromkeys(names, 0)
        self.failures: list[tuple[str, FailureReason, float]] = []
        self.replans: list[tuple[float, list[str]]] = []
        self._dist_cache: dict[str, tuple[tuple[float, float], np.ndarray]] = {}
        self._pose_field: dict[str, tuple[tuple[float, float], np.ndarray]] = {}   # field from the exact pose
        self._views = ViewCache()
        self._last_look: dict[str, float] = {}   # robot -> when its last camera frame counted for the tracks
        self._last_yaw: dict[str, tuple[float, float]] = {}   # robot -> (time, yaw) of its latest pose estimate
        self._failed_offer: dict[tuple[str, str], tuple] = {}   # (registry, robot): the regions an offer failed on

    # -- plans ------------------------------------------------------------------------------------
    def initial_plans(self) -> dict[str, RobotPlan]:
        """Team plans from the multi-robot coverage planner, computed once at the start."""
        if not self._plans:
            team_plan = _plan_coverage(self.grid, self.team, self.config.setting, None, self.config.plan_seed)
            for name in self.robots:
                self._plans[name] = team_plan.plans[name]
                self._versions[name] += 1
        return dict(self._plans)

    def plan_for(self, robot: str) -> RobotPlan:
        """``robot``'s current plan (the initial plans are computed on first use)."""
        self._check_robot(robot)
        if not self._plans:
            self.initial_plans()
        return self._plans[robot]

    def plan_version(self, robot: str) -> int:
        """Bumps whenever ``robot``'s plan changes, so the executive can restart coverage."""
        self._check_robot(robot)
        return self._versions[robot]

    def observed_mask(self) -> np.ndarray:
        """Cells already covered by the footprint the setting plans for (lidar, or camera for visual CPP)."""
        return planned_layer(self.search_map, self.config.setting)

    def waypoint_observed(self, pose: Pose2D, radius: float, fraction: float) -> bool:
        """Whether ``fraction`` of the free cells within ``radius`` of ``pose`` are in ``observed_mask()``."""
        return area_seen(self.observed_mask(), self.grid, pose, radius, fraction)

    def request_replan(self, robots: list[str] | None = None) -> None:
        """Replan ``robots`` (default: every healthy robot) from their current poses over what is unobserved."""
        if robots is None:
            robots = [n for n, r in self.robots.items() if not r.failed]
        for n in robots:
            self._check_robot(n)
        robots = [n for n in robots if not self.robots[n].failed]
        if not robots:
            return
        if not self._plans:
            self.initial_plans()
        team_plan = _replan_coverage(self.grid, [self.robots[n].spec for n in robots],
                                     {n: self.robots[n].pose for n in robots}, self.config.setting,
                                     self.observed_mask(), self.config.plan_seed + len(self.replans) + 1)
        for n in robots:
            self._plans[n] = team_plan.plans[n]
            self._versions[n] += 1
        self.replans.append((self.clock.now(), list(robots)))

    # -- observations ------------------------------------------------------------------------------
    def observe(self, robot: str, estimate: PoseEstimate | None, fovs: Sequence[FoV],
                regions: Sequence[RegionSighting] = (), detections: Sequence[Detection] = ()) -> None:
        """One localization step of ``robot``: search map, region registry, detections; counts as heartbeat."""
        rec = self._check_robot(robot)
        now = self.clock.now()
        rec.last_heard = now
        turn_rate = 0.0
        if estimate is not None:
            rec.pose = estimate.pose
            turn_rate = self._turn_rate(robot, estimate.pose.yaw, now)
        camera = False
        for fov in fovs:
            self.search_map.update(fov)
            camera |= fov.kind == "camera"
        if regions and self.config.live:
            self.registry.merge(robot, regions, now)
        if camera or regions:
            self.registry.prune_seen(self.camera_seen)
        touched = {self.tracks.add(det).id: None for det in detections}
        dead = [t for fov in self._frame_fovs(robot, fovs, now)
                for t in self.tracks.look(fov, set(touched), now, turn_rate)]
        self._refresh_verify([self.tracks.get(t) for t in touched if t in self.tracks], now)
        self._refresh_verify(dead, now, gone=True)

    def _turn_rate(self, robot: str, yaw: float, now: float) -> float:
        """The robot's yaw rate (rad/s) from its last two pose estimates (0 for the first)."""
        last = self._last_yaw.get(robot)
        self._last_yaw[robot] = (now, yaw)
        if last is None or now <= last[0]:
            return 0.0
        return math.remainder(yaw - last[1], math.tau) / (now - last[0])

    def _frame_fovs(self, robot: str, fovs: Sequence[FoV], now: float) -> list[FoV]:
        """The camera FoVs of this step that count as a new camera frame for the tracks' misses: at most one per
        frame period of the robot's camera (steps faster than its frames would count one frame twice)."""
        cams = [f for f in fovs if f.kind == "camera"]
        period = 1.0 / self.robots[robot].spec.camera.rate
        if not cams or now - self._last_look.get(robot, -math.inf) < 0.9 * period:
            return []
        self._last_look[robot] = now
        return cams

    def camera_seen(self, xy: NDArray[np.float64]) -> NDArray[np.bool_]:
        """Whether each (N, 2) point lies in a cell some camera has seen."""
        return np.asarray(self.search_map.camera_seen_at(np.asarray(xy, dtype=float).reshape(-1, 2)), dtype=bool)

    def teammate_poses(self, robot: str) -> dict[str, Pose2D]:
        """The last pose each other robot reported (its start pose until it reports one)."""
        self._check_robot(robot)
        return {n: r.pose for n, r in self.robots.items() if n != robot}

    def _refresh_verify(self, tracks: list[ObjectTrack], now: float, gone: bool = False) -> None:
        """Unconfirmed tracks of the goal class go to the verify registry; confirmed and deleted (``gone``)
        ones are done there (never offered again)."""
        sightings = [_TrackSighting(t.id, t.x, t.y, t.detections, t.first_seen, t.last_seen,
                                    INSPECTED if t.confirmed or gone else OPEN)
                     for t in tracks if t.label == self.config.object_class]
        if sightings:
            self.verify.merge(VERIFY_SOURCE, sightings, now)

    def confirmed_objects(self) -> list[ObjectTrack]:
        """Confirmed tracks of the class the mission looks for, in the order they were confirmed."""
        return self.tracks.confirmed(self.config.object_class)

    def object_tracks(self) -> list[ObjectTrack]:
        """Every track, of any class, confirmed or not, and the latest deleted ones (for the record and the scorer)."""
        return self.tracks.tracks() + self.tracks.deleted_tracks()

    @property
    def objects_total(self) -> int:
        """How many objects of ``object_class`` the mission looks for."""
        return self.config.object_count

    def done(self) -> bool:
        """``object_count`` objects of the class confirmed: the mission is over."""
        return len(self.confirmed_objects()) >= self.objects_total

    def entropy(self) -> float:
        """Entropy of the team search map (eq. 1)."""
        return float(self.search_map.entropy())

    def regions(self) -> list[TeamRegion]:
        """Every team region (any state); ``registry`` holds the claims."""
        return self.registry.all()

    # -- inspection regions ------------------------------------------------------------------------
    def offer_region(self, robot: str, pose: Pose2D) -> PriorityWaypoint | None:
        """Nearest open unclaimed region by path distance, with a pose to view it from; claims it for ``robot``."""
        if not self.config.live:
            return None
        return self._offer(self.registry, "region", robot, pose, self.registry.available())

    def release_region(self, robot: str, region_id: str, inspected: bool, halted: bool = False) -> None:
        """``robot`` hands its claim on ``region_id`` back (inspected: done; otherwise open again, an attempt
        unless ``halted``)."""
        self._check_robot(robot)
        self.registry.release(region_id, robot, inspected, halted)

    def offer_track(self, robot: str, pose: Pose2D) -> PriorityWaypoint | None:
        """Nearest unconfirmed track of the goal class unseen for ``verify_after`` s, with a pose to view it
        from (region_id: the track id); claims it for ``robot``."""
        late = self.clock.now() - self.config.verify_after
        offer = self._offer(self.verify, "track", robot, pose,
                            [r for r in self.verify.available() if r.last_seen <= late])
        if offer is None:
            return None
        (_robot, track_id), = self.verify.get(offer.region_id).sources
        return PriorityWaypoint(track_id, offer.pose)

    def release_track(self, robot: str, track_id: str, inspected: bool, halted: bool = False) -> None:
        """``robot`` hands its claim on track ``track_id`` back (inspected: looked at). A claim that leaves the
        track undecided, looked at or not, is one of its ``verify_claims`` (a ``halted`` one is none): it is
        offered again until then, as the test, not the visit, is what settles a track."""
        self._check_robot(robot)
        team_id = self.verify.team_id(VERIFY_SOURCE, track_id)
        if team_id is None:
            raise KeyError(f"no object track '{track_id}' to release")
        decided = self.track_decided(track_id)
        self.verify.release(team_id, robot, inspected and decided, halted and not decided)

    def track_decided(self, track_id: str) -> bool:
        """Whether the tracks' test is done with ``track_id``: confirmed, or no longer kept (deleted or dropped)."""
        return track_id not in self.tracks or self.tracks.get(track_id).confirmed

    def _offer(self, registry: RegionRegistry, kind: str, robot: str, pose: Pose2D,
               candidates: list[TeamRegion]) -> PriorityWaypoint | None:
        """The nearest of ``candidates`` by path with a viewpoint ``robot`` reaches, claimed in ``registry``."""
        rec = self._check_robot(robot)
        if rec.failed or not candidates:
            return None
        # which poses view a region does not depend on the robot's pose, nor (within its connected free
        # space) whether it reaches one: an offer that failed fails again until the candidates change
        key = tuple((r.id, r.x, r.y) for r in candidates)
        if self._failed_offer.get((kind, robot)) == key:
            return None
        dist = self._path_distances(robot, pose, candidates)
        # nearest first; a region with no reachable cell around it (an object in a pocket no robot enters)
        # comes last but is still tried: a viewpoint outside the pocket may see it
        ranked = sorted(zip(dist, candidates), key=lambda p: p[0])
        for _d, region in ranked[:self.config.offer_candidates]:
            region.no_viewpoint = False
            view = self._viewpoint_for(region, rec.spec, pose)
            if view is None:
                if region.no_viewpoint:          # no pose anywhere sees it: never offer it again
                    registry.mark_no_viewpoint(region.id)
                continue                         # only this robot cannot reach a viewpoint
            registry.claim(region.id, robot, self.clock.now())
            self._failed_offer.pop((kind, robot), None)
            return PriorityWaypoint(region.id, view)
        self._failed_offer[(kind, robot)] = tuple((r.id, r.x, r.y) for r in candidates if r.available)
        return None

    def _path_distances(self, robot: str, pose: Pose2D, regions: list[TeamRegion]) -> np.ndarray:
        xy = np.array([[r.x, r.y] for r in regions])
        cached = self._dist_cache.get(robot)
        if cached is None or math.hypot(cached[0][0] - pose.x, cached[0][1] - pose.y) > self.config.distance_reuse:
            cached = ((pose.x, pose.y), self.navgrid.distance_field((pose.x, pose.y)))
            self._dist_cache[robot] = cached
        field_ = cached[1]
        rr, cc = self.grid.world_to_cell(xy)
        rr, cc = np.asarray(rr), np.asarray(cc)
        h, w = field_.shape
        out = np.full(len(xy), np.inf)
        near = max(1, int(round(0.4 / self.grid.resolution)))
        far = max(near, int(round(self.config.region_reach / self.grid.resolution)))
        for i, (r, c) in enumerate(zip(rr, cc)):
            # a region sits on an obstacle: the nearest free cell around it (within 0.4 m, so not across a
            # wall); in a pocket no robot enters, within region_reach
            for k in (near, far):
                r0, r1, c0, c1 = max(r - k, 0), min(r + k + 1, h), max(c - k, 0), min(c + k + 1, w)
                if r0 < r1 and c0 < c1:
                    out[i] = float(np.min(field_[r0:r1, c0:c1]))
                if np.isfinite(out[i]):
                    break
        return out

    def _viewpoint_for(self, region: TeamRegion, spec: RobotSpec, pose: Pose2D) -> Pose2D | None:
        """A reachable pose facing the region within camera range with line of sight (None sets
        ``region.no_viewpoint`` when no robot could view it from anywhere)."""
        xy = (pose.x, pose.y)
        # whether the robot reaches a viewpoint at all is the same from any pose of its connected free space:
        # ask the distance field kept for the offer's ranking first, and compute the one from the exact pose
        # (which ranks the viewpoints) only for a region that passes
        coarse = self._dist_cache[spec.name][1]
        if priority_waypoint(region, self.navgrid, spec.camera, self.segments, robot_xy=xy, field=coarse,
                             cache=self._views, **self._viewpoint) is None:
            return None
        return priority_waypoint(region, self.navgrid, spec.camera, self.segments, robot_xy=xy,
                                 field=self._field_at_pose(spec.name, pose), cache=self._views, **self._viewpoint)

    def _field_at_pose(self, robot: str, pose: Pose2D) -> np.ndarray:
        """The robot's distance field from exactly ``pose``, computed once per pose (all regions of an offer)."""
        cached = self._pose_field.get(robot)
        if cached is None or cached[0] != (pose.x, pose.y):
            cached = ((pose.x, pose.y), self.navgrid.distance_field(np.array([pose.x, pose.y], dtype=float)))
            self._pose_field[robot] = cached
        return cached[1]

    # -- robot health -------------------------------------------------------------------------------
    def report_failure(self, robot: str, reason: FailureReason) -> None:
        """``robot`` is out for good: release its claims; with reallocation, replan the survivors."""
        rec = self._check_robot(robot)
        if rec.failed:
            return
        rec.failed, rec.reason, rec.failed_at = True, FailureReason(reason), self.clock.now()
        self.failures.append((robot, rec.reason, rec.failed_at))
        self.registry.release_all(robot)
        self.verify.release_all(robot)
        if self.config.reallocate_on_failure:
            self.request_replan(None)

    def check_heartbeats(self, now: float | None = None) -> list[str]:
        """Mark robots silent for longer than heartbeat_timeout as failed (COMMS_LOST); returns them."""
        now = self.clock.now() if now is None else now
        lost = [n for n, r in self.robots.items()
                if not r.failed and now - r.last_heard > self.config.heartbeat_timeout]
        for n in lost:
            self.report_failure(n, FailureReason.COMMS_LOST)
        return lost

    def healthy_robots(self) -> list[str]:
        """Robots not marked failed."""
        return [n for n, r in self.robots.items() if not r.failed]

    def _check_robot(self, robot: str) -> RobotRecord:
        try:
            return self.robots[robot]
        except KeyError:
            raise KeyError(f"unknown robot '{robot}'; team: {sorted(self.robots)}") from None


@dataclass(frozen=True)
class _TrackSighting:
    """An object track as the verify registry merges it (the fields of a RegionSighting)."""

    id: str
    x: float
    y: float
    support: int
    first_seen: float
    last_seen: float
    state: str


# -- collaborators ---------------------------------------------------------------------------------
def _static_grid(world: World, resolution: float) -> OccupancyGrid:
    if hasattr(world, "static_grid"):
        return world.static_grid(resolution)
    return rasterize(world.map, resolution)


def _make_search_map(grid: OccupancyGrid, params: dict[str, Any], segments: np.ndarray) -> SearchMap:
    return SearchMap(grid, SearchMapParams.from_dict(params, "search_map"), los_segments=segments)


def _plan_coverage(grid: OccupancyGrid, team: list[RobotSpec], setting: str, observed: np.ndarray | None,
                   seed: int) -> TeamPlan:
    return plan_coverage(grid, team, setting, observed=observed, seed=seed)


def _replan_coverage(grid: OccupancyGrid, team: list[RobotSpec], poses: dict[str, Pose2D], setting: str,
                     observed: np.ndarray, seed: int) -> TeamPlan:
    """Replan from the current (estimated, possibly drifted) poses over what is not yet observed."""
    return replan_coverage(grid, team, poses, setting, observed=observed, seed=seed)
