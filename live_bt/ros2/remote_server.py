"""The search server over ROS 2, robot side: ``RemoteServer`` is a robot process's ServerPort.

It sends the robot's localization steps and requests to the server as requests signed with the team
token (team_auth.py; the first one registers this process as the robot), publishes the same steps on
the robot's display topics for teammates and viewers, and keeps what the server sends back (plan,
status, team regions, replies to offers). The seen layers (for the robot's region tracker and the
waypoint manager's skip of observed waypoints) come from a local search map fed with this robot's
FoVs and its teammates' (``/<mate>/fov``); teammates' poses come from ``/<mate>/pose``.
"""

from __future__ import annotations

import json
import time
from collections.abc import Sequence
from typing import Any

import numpy as np
from numpy.typing import NDArray

from ..clock import Clock
from ..detection import Detection
from ..fov import FoV
from ..geometry import Pose2D
from ..maps.occupancy import OccupancyGrid
from ..robot import FailureReason, PoseEstimate
from ..team.port import PriorityWaypoint, RegionSighting
from ..team.search_map import SearchMap
from ..team.seen_area import area_seen, planned_layer
from .convert import (
    BadMessage,
    ReceivedPlan,
    RegionReport,
    detection_array,
    detection_markers,
    fov_markers,
    fovs_from_markers,
    grid_from_msg,
    plan_from_path,
    pose_from_msg,
    pose_stamped,
    region_markers,
    regions_from_markers,
    time_from_msg,
)
from .observation_json import observation_fields
from .ros_node import RosNode, reliable_latched
from .server_topics import (
    DETECTION_MARKERS_TOPIC,
    DETECTIONS_TOPIC,
    REQUEST_TOPIC,
    ROBOT_INPUT_LEAVES,
    SEARCH_MAP_TOPIC,
    STATUS_TOPIC,
    TEAM_REGIONS_TOPIC,
    robot_topic,
)
from .team_auth import RequestSigner


class RemoteServer:
    """Robot ``robot``'s view of the networked server (see the module docstring); it serves that robot only.

    Non-blocking: ``offer_region`` sends a request and returns None; the server's reply is returned by a
    later call (the runtime asks at every localization step). ``setting`` is the mission's planner
    setting: it picks the seen layer ``waypoint_observed`` reads, as on the server.
    """

    def __init__(self, ros: RosNode, robot: str, team: list[str], grid: OccupancyGrid, search_map: SearchMap,
                 clock: Clock, setting: str, token: bytes, offer_timeout: float = 2.0):
        # the message packages come with the optional ROS extra
        from geometry_msgs.msg import PoseStamped
        from nav_msgs.msg import OccupancyGrid as OccupancyGridMsg
        from nav_msgs.msg import Path
        from std_msgs.msg import String
        from vision_msgs.msg import Detection3DArray  # built by scripts/build_ros_msgs.py, not a PyPI package
        from visualization_msgs.msg import Marker, MarkerArray

        if robot not in team:
            raise KeyError(f"robot '{robot}' is not in the team {team}")
        self.ros, self.name, self.team, self.clock = ros, robot, list(team), clock
        self.grid, self.search_map, self.setting = grid, search_map, setting
        self.offer_timeout = offer_timeout
        self.String = String
        self._marker_add = Marker.ADD
        node = ros.node
        self._pose_pub = node.create_publisher(PoseStamped, robot_topic(robot, "pose"), 10)
        self._fov_pub = node.create_publisher(MarkerArray, robot_topic(robot, "fov"), 10)
        self._regions_pub = node.create_publisher(MarkerArray, robot_topic(robot, "inspection_regions"), 10)
        self._det_pub = node.create_publisher(Detection3DArray, DETECTIONS_TOPIC, 10)
        self._det_markers_pub = node.create_publisher(MarkerArray, DETECTION_MARKERS_TOPIC, 10)
        self._req_pub = node.create_publisher(String, REQUEST_TOPIC, 100)
        node.create_subscription(Path, robot_topic(robot, "global_plan"), self._on_plan, reliable_latched())
        node.create_subscription(Marker, robot_topic(robot, "priority_waypoint"), self._on_priority, 10)
        node.create_subscription(String, STATUS_TOPIC, self._on_status, reliable_latched())
        node.create_subscription(MarkerArray, TEAM_REGIONS_TOPIC, self._on_team_regions, reliable_latched())
        node.create_subscription(OccupancyGridMsg, SEARCH_MAP_TOPIC, self._on_map, reliable_latched())
        for mate in self.team:
            if mate != robot:    # teammates' FoVs too: the local seen layers then match the server's
                node.create_subscription(MarkerArray, robot_topic(mate, "fov"), self._on_mate_fov, 10)
                node.create_subscription(PoseStamped, robot_topic(mate, "pose"),
                                         lambda m, n=mate: self._on_mate_pose(n, m), 10)
        self._plan: ReceivedPlan | None = None
        self._version = 0
        self._status: dict[str, Any] = {}
        self._team_regions: list[RegionReport] = []
        self._mate_poses: dict[str, Pose2D] = {}
        self._seq = 0
        self._pending: dict[str, tuple[int, float]] = {}    # offer kind (region / track) -> (seq, sent at)
        self._sent_kind: dict[int, str] = {}                # seq -> kind of the offer requests sent
        self._replies: dict[int, tuple[float, str | None, Pose2D | None]] = {}
        self._last_regions: list[RegionSighting] | None = None
        self.active_node: str | None = None    # the robot's running tree node, sent with each step (for the bag)
        self.map_data: np.ndarray | None = None
        self.bad_messages = 0
        self.signer = RequestSigner(token, robot)
        self._registered_at: float | None = None   # wall time of the last register request

    # -- registration --------------------------------------------------------------------------------
    def register(self) -> None:
        """Register this process as the robot (again every 0.25 s until the server's status lists it)."""
        now = time.monotonic()
        if self.registered() or (self._registered_at is not None and now - self._registered_at < 0.25):
            return
        self._registered_at = now
        topics = [robot_topic(self.name, leaf) for leaf in ROBOT_INPUT_LEAVES]
        self._request("register", gids=self.ros.own_publisher_gids(topics))

    def registered(self) -> bool:
        """The server's status names this process's session as the robot."""
        return self.status().get("registered", {}).get(self.name) == self.signer.session

    # -- incoming ------------------------------------------------------------------------------------
    def _on_plan(self, msg: Any) -> None:
        try:
            plan = plan_from_path(msg)
        except BadMessage as exc:
            self.bad_messages += 1
            self.ros.log(f"{self.name}: dropped a bad global plan ({exc})", "warn")
            return
        with self.ros.lock:
            if self._plan is None or not _same_plan(self._plan, plan):   # the server republishes plans
                self._plan, self._version = plan, self._version + 1

    def _on_priority(self, msg: Any) -> None:
        try:
            pose = pose_from_msg(msg.pose) if msg.action == self._marker_add else None
        except BadMessage:
            self.bad_messages += 1
            return
        with self.ros.lock:
            self._replies[int(msg.id)] = (time_from_msg(msg.header.stamp), msg.text if pose else None, pose)

    def _on_status(self, msg: Any) -> None:
        try:
            status = json.loads(msg.data)
        except ValueError:
            self.bad_messages += 1
            return
        with self.ros.lock:
            self._status = status if isinstance(status, dict) else {}

    def _on_team_regions(self, msg: Any) -> None:
        try:
            regions = regions_from_markers(msg)
        except BadMessage:
            self.bad_messages += 1
            return
        with self.ros.lock:
            self._team_regions = regions

    def _on_mate_fov(self, msg: Any) -> None:
        try:
            fovs = fovs_from_markers(msg)
        except BadMessage:
            self.bad_messages += 1
            return
        with self.ros.lock:
            for f in fovs[:4]:
                self.search_map.update(f)

    def _on_mate_pose(self, mate: str, msg: Any) -> None:
        try:
            pose = pose_from_msg(msg.pose)
        except BadMessage:
            self.bad_messages += 1
            return
        with self.ros.lock:
            self._mate_poses[mate] = pose

    def _on_map(self, msg: Any) -> None:
        try:
            data = grid_from_msg(msg)[0]
        except BadMessage:
            self.bad_messages += 1
            return
        with self.ros.lock:
            self.map_data = data

    # -- ServerPort ----------------------------------------------------------------------------------
    def plan_for(self, robot: str) -> ReceivedPlan | None:
        """The last plan the server published for this robot (None until one arrived)."""
        self._check_robot(robot)
        with self.ros.lock:
            return self._plan

    def plan_version(self, robot: str) -> int:
        """Counts the distinct plans received (the server republishes the same plan now and then)."""
        self._check_robot(robot)
        with self.ros.lock:
            return self._version

    def request_replan(self, robots: list[str] | None = None) -> None:
        """Ask the server to replan ``robots`` (None: every healthy robot); the plans come on global_plan."""
        self._request("request_replan", robots=robots)

    def observe(self, robot: str, estimate: PoseEstimate | None, fovs: Sequence[FoV],
                regions: Sequence[RegionSighting] = (), detections: Sequence[Detection] = ()) -> None:
        """Send one localization step (and show it on the display topics); this robot's FoVs also go into the
        local search map."""
        self._check_robot(robot)
        now = self.clock.now()
        send_regions = bool(regions) or bool(self._last_regions)   # an empty list after regions: all dropped
        self._request("observe", t=now, **observation_fields(estimate.pose if estimate is not None else None, fovs,
                                                              list(regions) if send_regions else None, detections,
                                                              self.active_node))
        if estimate is not None:
            self._pose_pub.publish(pose_stamped(estimate.pose, now))
        if fovs:
            self._fov_pub.publish(fov_markers(list(fovs), now))
            with self.ros.lock:
                for f in fovs:
                    self.search_map.update(f)
        if send_regions:
            self._regions_pub.publish(region_markers(list(regions), now))
            self._last_regions = list(regions)
        if detections:
            self._det_pub.publish(detection_array(list(detections)))
            self._det_markers_pub.publish(detection_markers(list(detections)))

    def camera_seen(self, xy: NDArray[np.float64]) -> NDArray[np.bool_]:
        """Whether each (N, 2) point lies in a cell a camera of the team has seen (local search map)."""
        with self.ros.lock:
            return np.asarray(self.search_map.camera_seen_at(np.asarray(xy, dtype=float).reshape(-1, 2)),
                              dtype=bool)

    def waypoint_observed(self, pose: Pose2D, radius: float, fraction: float) -> bool:
        """Whether ``fraction`` of the free cells within ``radius`` of ``pose`` are seen (local search map)."""
        with self.ros.lock:
            return area_seen(planned_layer(self.search_map, self.setting), self.grid, pose, radius, fraction)

    def teammate_poses(self, robot: str) -> dict[str, Pose2D]:
        """The last pose each teammate published (teammates not heard from yet are left out)."""
        self._check_robot(robot)
        with self.ros.lock:
            return dict(self._mate_poses)

    def offer_region(self, robot: str, pose: Pose2D) -> PriorityWaypoint | None:
        """The server's reply to an earlier region offer request, else None (sending a request when none is pending)."""
        return self._offer(robot, pose, "region")

    def release_region(self, robot: str, region_id: str, inspected: bool, halted: bool = False) -> None:
        """Send the release of a claimed region."""
        self._release(robot, region_id, inspected, "region", halted)

    def offer_track(self, robot: str, pose: Pose2D) -> PriorityWaypoint | None:
        """The server's reply to an earlier track offer request, else None (sending a request when none is pending)."""
        return self._offer(robot, pose, "track")

    def release_track(self, robot: str, track_id: str, inspected: bool, halted: bool = False) -> None:
        """Send the release of a claimed track."""
        self._release(robot, track_id, inspected, "track", halted)

    def track_decided(self, track_id: str) -> bool:
        """The server's last status lists ``track_id`` as confirmed or among its latest deleted tracks."""
        status = self.status()
        return track_id in status.get("found", {}) or track_id in status.get("deleted", ())

    def _offer(self, robot: str, pose: Pose2D, kind: str) -> PriorityWaypoint | None:
        self._check_robot(robot)
        now = time.monotonic()
        with self.ros.lock:
            pending = self._pending.get(kind)
            reply = self._replies.pop(pending[0], None) if pending else None
            waiting = {p[0] for p in self._pending.values()}
            stale = [(seq, r[1]) for seq, r in self._replies.items() if seq not in waiting]
            for seq, _ in stale:
                del self._replies[seq]
            late = [(self._sent_kind.pop(seq, "region"), claim) for seq, claim in stale if claim is not None]
        for claim_kind, claim in late:   # a late reply to a request given up on: hand its claim back
            self._release(robot, claim, False, claim_kind)
        with self.ros.lock:
            if reply is not None and pending is not None:
                del self._pending[kind]
                self._sent_kind.pop(pending[0], None)
                if reply[1] is not None and reply[2] is not None:
                    return PriorityWaypoint(reply[1], reply[2])
                return None
            if pending is not None and now - pending[1] < self.offer_timeout:
                return None
            self._seq += 1
            self._pending[kind] = (self._seq, now)
            seq = self._seq
            self._sent_kind[seq] = kind
            for old in [s for s in self._sent_kind if s < seq - 64]:     # bounded: requests long given up on
                del self._sent_kind[old]
        extra = {"kind": kind} if kind != "region" else {}
        self._request("offer_region", seq=seq, pose=[pose.x, pose.y, pose.yaw], **extra)
        return None

    def _release(self, robot: str, claim: str, inspected: bool, kind: str, halted: bool = False) -> None:
        self._check_robot(robot)
        extra: dict[str, Any] = {"kind": kind} if kind != "region" else {}
        if halted:
            extra["halted"] = True
        self._request("release_region", region=str(claim), inspected=bool(inspected), **extra)

    def report_failure(self, robot: str, reason: FailureReason) -> None:
        """Send the failure report."""
        self._check_robot(robot)
        self._request("report_failure", reason=str(FailureReason(reason)))

    def done(self) -> bool:
        """The server's status says the mission's objects are confirmed."""
        return bool(self.status().get("done", False))

    # -- the server's status, for the robot process ----------------------------------------------------
    def has_plan(self) -> bool:
        return self.plan_for(self.name) is not None

    def status(self) -> dict[str, Any]:
        """The last /search_server/status (JSON object) received."""
        with self.ros.lock:
            return dict(self._status)

    def confirmed_objects(self) -> dict[str, Detection]:
        """The confirmed tracks the server's status lists, by track id (position, confirmation time and robot)."""
        found = self.status().get("found", {}) or {}
        return {t: Detection(str(d["label"]), float(d["x"]), float(d["y"]), float(d["t"]), str(d["robot"]))
                for t, d in found.items()}

    @property
    def objects_total(self) -> int:
        return int(self.status().get("total", 0))

    def failed_robots(self) -> dict[str, FailureReason]:
        """Robots the server marked failed, with the reason."""
        failed = self.status().get("failed", {}) or {}
        return {n: FailureReason(r) for n, r in failed.items()}

    def healthy_robots(self) -> list[str]:
        failed = self.failed_robots()
        return [n for n in self.team if n not in failed]

    def regions(self) -> list[RegionReport]:
        """The team regions the server last published."""
        with self.ros.lock:
            return list(self._team_regions)

    def _request(self, op: str, **fields: Any) -> None:
        self._req_pub.publish(self.String(data=json.dumps(self.signer.sign({"op": op, **fields}))))

    def _check_robot(self, robot: str) -> None:
        if robot != self.name:
            raise KeyError(f"unknown robot '{robot}' for the server port of '{self.name}'")


def _same_plan(a: ReceivedPlan, b: ReceivedPlan) -> bool:
    return len(a.waypoints) == len(b.waypoints) and all(
        abs(p.x - q.x) < 1e-9 and abs(p.y - q.y) < 1e-9 and abs(p.yaw - q.yaw) < 1e-9
        for p, q in zip(a.waypoints, b.waypoints))
