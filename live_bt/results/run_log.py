"""RunLog: what the runner records as a mission goes, for result.json, the plots and the bag.

Cheap to call every step: poses are appended to lists, scans and search-map snapshots are throttled
(``scan_period``, ``map_period``), region snapshots are kept only when they change.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ..detection import Detection
from ..fov import FoV
from ..geometry import Pose2D
from ..scan import LaserScan


@dataclass
class PoseSample:
    t: float
    estimate: Pose2D
    truth: Pose2D | None


@dataclass
class MapSnapshot:
    t: float
    data: np.ndarray        # (H, W) int8, 0..100 or -1
    resolution: float
    origin: Pose2D


@dataclass
class RegionSnapshot:
    t: float
    regions: list[dict]     # id, x, y, support, state (and claimed_by when known)


@dataclass
class RobotTrack:
    """Everything recorded about one robot."""

    poses: list[PoseSample] = field(default_factory=list)
    scans: list[tuple[float, LaserScan]] = field(default_factory=list)
    plans: list[tuple[float, Any]] = field(default_factory=list)
    priority_waypoints: list[dict] = field(default_factory=list)
    statuses: list[dict] = field(default_factory=list)
    fovs: list[tuple[float, list[FoV]]] = field(default_factory=list)
    nodes: list[tuple[float, str]] = field(default_factory=list)        # (t, active tree node) when it changes
    _last_scan_t: float = -math.inf


class RunLog:
    """The recording API the runner calls as it goes: poses, scans, plans, search map, regions, events."""

    def __init__(self, world: Any = None, scan_period: float = 0.5, map_period: float = 1.0):
        self.world = world
        self.scan_period = float(scan_period)
        self.map_period = float(map_period)
        self.robots: dict[str, RobotTrack] = {}
        self.maps: list[MapSnapshot] = []
        self.region_snapshots: list[RegionSnapshot] = []
        self.detections: list[Detection] = []
        self.entropies: list[tuple[float, float]] = []
        self.events: list[tuple[float, str]] = []
        self._last_map_t = -math.inf
        self._last_regions_key: tuple | None = None

    def set_world(self, world: Any) -> None:
        """The world the run used (static map and targets for the plots)."""
        self.world = world

    def track(self, robot: str) -> RobotTrack:
        tr = self.robots.get(robot)
        if tr is None:
            tr = self.robots[robot] = RobotTrack()
        return tr

    # -- recording ------------------------------------------------------------------------------
    def pose(self, robot: str, t: float, estimate: Pose2D, truth: Pose2D | None = None) -> None:
        self.track(robot).poses.append(PoseSample(float(t), _as_pose(estimate), None if truth is None
                                                  else _as_pose(truth)))

    def scan(self, robot: str, t: float, scan: LaserScan) -> None:
        """Keep at most one scan per ``scan_period`` per robot."""
        tr = self.track(robot)
        if t - tr._last_scan_t >= self.scan_period - 1e-9:
            tr._last_scan_t = float(t)
            tr.scans.append((float(t), scan))

    def plan(self, robot: str, t: float, plan: Any) -> None:
        self.track(robot).plans.append((float(t), plan))

    def search_map(self, t: float, data: Any, resolution: float | None = None, origin: Pose2D | None = None,
                   force: bool = False) -> bool:
        """A search-map snapshot (int8 0..100 / -1), at most one per ``map_period``; True when kept.

        ``data`` may be the array, an OccupancyGrid-like object with ``data``, ``resolution``, ``origin``,
        or a zero-argument callable returning either (called only when the snapshot is kept).
        """
        if not self.wants_search_map(t) and not force:
            return False
        if callable(data):
            data = data()
        if hasattr(data, "data") and not isinstance(data, np.ndarray):
            resolution = data.resolution if resolution is None else resolution
            origin = data.origin if origin is None else origin
            data = data.data
        if resolution is None or origin is None:
            raise ValueError("search_map needs the grid resolution and origin")
        self._last_map_t = float(t)
        self.maps.append(MapSnapshot(float(t), np.array(data, dtype=np.int8, copy=True), float(resolution),
                                     _as_pose(origin)))
        return True

    def wants_search_map(self, t: float) -> bool:
        """Whether a search-map snapshot at ``t`` would be kept (lets callers skip building one)."""
        return t - self._last_map_t >= self.map_period - 1e-9

    def regions(self, t: float, regions: list) -> None:
        """A snapshot of the (team or robot) inspection regions, kept when it differs from the last."""
        rows = [_region_dict(r) for r in regions]
        key = tuple((r["id"], r["state"], round(r["x"], 2), round(r["y"], 2)) for r in rows)
        if key == self._last_regions_key:
            return
        self._last_regions_key = key
        self.region_snapshots.append(RegionSnapshot(float(t), rows))

    def detection(self, det: Detection) -> None:
        self.detections.append(det)

    def entropy(self, t: float, value: float) -> None:
        self.entropies.append((float(t), float(value)))

    def priority_waypoint(self, robot: str, t: float, region_id: str, pose: Pose2D) -> None:
        p = _as_pose(pose)
        self.track(robot).priority_waypoints.append({"t": float(t), "region_id": str(region_id),
                                                     "pose": [p.x, p.y, p.yaw]})

    def fovs(self, robot: str, t: float, fovs: list[FoV]) -> None:
        """The sensor footprints the robot's localization step sent to the server (map frame)."""
        self.track(robot).fovs.append((float(t), list(fovs)))

    def active_node(self, robot: str, t: float, name: str) -> None:
        """The robot's running tree node, kept when it differs from the last one recorded."""
        nodes = self.track(robot).nodes
        if not nodes or nodes[-1][1] != name:
            nodes.append((float(t), str(name)))

    def robot_status(self, robot: str, t: float, status: str, reason: Any = None) -> None:
        self.track(robot).statuses.append({"t": float(t), "status": str(status),
                                           "reason": None if reason is None else str(reason)})

    def event(self, t: float, text: str) -> None:
        self.events.append((float(t), str(text)))

    # -- summaries ------------------------------------------------------------------------------
    def trajectory(self, robot: str, truth: bool = True) -> np.ndarray:
        """(N, 3) x, y, yaw of the robot: the true poses when recorded (and ``truth``), else the estimates."""
        tr = self.robots.get(robot)
        if tr is None or not tr.poses:
            return np.zeros((0, 3))
        use_truth = truth and all(p.truth is not None for p in tr.poses)
        return np.array([(p.truth if use_truth else p.estimate).as_tuple() for p in tr.poses], dtype=float)

    def times(self, robot: str) -> np.ndarray:
        tr = self.robots.get(robot)
        return np.array([p.t for p in tr.poses]) if tr else np.zeros(0)

    def path_length(self, robot: str, truth: bool = True) -> float:
        """Distance travelled (m) along the recorded trajectory."""
        xy = self.trajectory(robot, truth)[:, :2]
        return float(np.sum(np.hypot(*np.diff(xy, axis=0).T))) if len(xy) > 1 else 0.0

    def active_time(self, robot: str, moving_eps: float = 1e-3) -> float:
        """Time (s) from the first pose to the last pose at which the robot was still moving."""
        t = self.times(robot)
        if len(t) < 2:
            return 0.0
        xy = self.trajectory(robot)[:, :2]
        step = np.hypot(*np.diff(xy, axis=0).T)
        moving = np.nonzero(step > moving_eps)[0]
        return float(t[moving[-1] + 1] - t[0]) if len(moving) else 0.0

    def final_status(self, robot: str) -> dict | None:
        tr = self.robots.get(robot)
        return tr.statuses[-1] if tr and tr.statuses else None

    def all_regions(self) -> dict[str, dict]:
        """Every region ever recorded, with its last known state (for plots)."""
        out: dict[str, dict] = {}
        for snap in self.region_snapshots:
            for r in snap.regions:
                out[r["id"]] = r
        return out


def _as_pose(p: Any) -> Pose2D:
    if isinstance(p, Pose2D):
        return p
    if hasattr(p, "pose"):
        return _as_pose(p.pose)
    x, y, *rest = p
    return Pose2D(float(x), float(y), float(rest[0]) if rest else 0.0)


def _region_dict(r: Any) -> dict:
    if isinstance(r, dict):
        d = dict(r)
    else:
        d = {"id": str(r.id), "x": float(r.x), "y": float(r.y), "support": int(getattr(r, "support", 1)),
             "state": str(getattr(r, "state", "open"))}
        if getattr(r, "claimed_by", None):
            d["claimed_by"] = r.claimed_by
    d["id"] = str(d["id"])
    d.setdefault("state", "open")
    return d
