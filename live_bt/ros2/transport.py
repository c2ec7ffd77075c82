"""The search server over ROS 2: ``ServerNode`` serves a SearchServer, ``RemoteServer`` is a robot's view of it.

Topics (DDS is the distributed layer; every message type is a standard one):

  robot -> server   /<robot>/pose                geometry_msgs/PoseStamped   each localization step (heartbeat)
                    /<robot>/fov                 visualization_msgs/MarkerArray  lidar + camera FoV polygons
                    /<robot>/inspection_regions  visualization_msgs/MarkerArray  the robot's LIVE tracker regions
                    /detections                  visualization_msgs/MarkerArray  "<target> by <robot>" (team-wide)
                    /search_server/request       std_msgs/String (JSON): offer_region, release_region,
                                                 report_failure, request_replan
  server -> robots  /<robot>/global_plan         nav_msgs/Path (latched)     the coverage waypoints
                    /<robot>/priority_waypoint   visualization_msgs/Marker   reply to offer_region (id = seq)
                    /search_map                  nav_msgs/OccupancyGrid (latched, ~1 Hz)
                    /inspection_regions          visualization_msgs/MarkerArray (latched)  team regions
                    /search_server/status        std_msgs/String (JSON, latched): found targets, done,
                                                 failed robots, plan versions, entropy, drop counters

Marker encodings are in convert.py. Every message the server receives passes a MessageGate
(validation.py) first: a bad or hostile one is dropped with a log line and counted, never applied.
Callbacks run in the node's spin thread under its lock; the owner calls ``periodic()`` under it too.
"""

from __future__ import annotations

import json
import math
import time
from dataclasses import dataclass
from types import SimpleNamespace
from typing import Any

from ..detection import Detection
from ..geometry import Pose2D
from ..robot import FailureReason, PoseEstimate
from ..team.search_server import PriorityWaypoint, Transport
from .convert import (
    BadMessage,
    check_frame,
    detection_markers,
    detections_from_markers,
    fov_markers,
    fovs_from_markers,
    grid_from_msg,
    occupancy_grid_msg,
    path_msg,
    plan_from_path,
    pose_from_msg,
    pose_stamped,
    priority_marker,
    region_markers,
    regions_from_markers,
    time_from_msg,
)
from .validation import GateLimits, MessageGate, Rejected, fov_reach

REQUEST_TOPIC = "/search_server/request"
STATUS_TOPIC = "/search_server/status"
OPS = ("offer_region", "release_region", "report_failure", "request_replan")


def robot_topic(robot: str, leaf: str) -> str:
    return f"/{robot}/{leaf}"


@dataclass
class ServerTopicsConfig:
    """Publishing periods (s, wall time) of the server's team-wide topics."""

    status_period: float = 0.5
    map_period: float = 1.0
    discovery_period: float = 2.0
    plan_period: float = 2.0


class ServerNode:
    """Serves ``server`` (a team.search_server.SearchServer) on ``ros`` (a RosNode); see the module docstring."""

    def __init__(self, server, ros, limits: GateLimits | None = None, config: ServerTopicsConfig | None = None,
                 run_log=None):
        from geometry_msgs.msg import PoseStamped
        from nav_msgs.msg import OccupancyGrid, Path
        from std_msgs.msg import String
        from visualization_msgs.msg import Marker, MarkerArray

        from .ros_node import reliable_latched

        self.server, self.ros, self.config = server, ros, config or ServerTopicsConfig()
        self.run_log = run_log
        self.String = String
        node = ros.node
        team = list(server.robots)
        grid = server.grid
        bounds = (grid.origin.x, grid.origin.y, grid.origin.x + grid.width * grid.resolution,
                  grid.origin.y + grid.height * grid.resolution)
        reach = {n: fov_reach(r.spec) for n, r in server.robots.items()}
        self.gate = MessageGate(team, bounds, reach, time.monotonic, lambda s: ros.log(s, "warn"), limits)
        self._plan_pub, self._pw_pub, self._versions = {}, {}, {}
        for name in team:
            node.create_subscription(PoseStamped, robot_topic(name, "pose"),
                                     lambda m, n=name: self._guard(n, "pose", self._on_pose, m), 10)
            node.create_subscription(MarkerArray, robot_topic(name, "fov"),
                                     lambda m, n=name: self._guard(n, "fov", self._on_fov, m), 10)
            node.create_subscription(MarkerArray, robot_topic(name, "inspection_regions"),
                                     lambda m, n=name: self._guard(n, "inspection_regions", self._on_regions, m), 10)
            self._plan_pub[name] = node.create_publisher(Path, robot_topic(name, "global_plan"), reliable_latched())
            self._pw_pub[name] = node.create_publisher(Marker, robot_topic(name, "priority_waypoint"), 10)
        node.create_subscription(MarkerArray, "/detections", lambda m: self._guard(None, "detections",
                                                                                   self._on_detections, m), 10)
        node.create_subscription(String, REQUEST_TOPIC, lambda m: self._guard(None, "request", self._on_request, m),
                                 50)
        self._map_pub = node.create_publisher(OccupancyGrid, "/search_map", reliable_latched())
        self._regions_pub = node.create_publisher(MarkerArray, "/inspection_regions", reliable_latched())
        self._status_pub = node.create_publisher(String, STATUS_TOPIC, reliable_latched())
        self._next = {"status": 0.0, "map": 0.0, "discovery": 0.0, "plans": 0.0}
        self.unknown_publishers: set[str] = set()
        self.status_dirty = True

    # -- receiving ---------------------------------------------------------------------------------
    def _guard(self, robot: str | None, topic: str, fn, msg) -> None:
        """Apply ``fn(robot, msg)`` if the message passes; otherwise drop and count it (never raise)."""
        with self.ros.lock:
            try:
                if robot is not None:
                    self.gate.rate(robot, topic)
                fn(robot, msg)
                self.gate.accept(topic)
            except Rejected as rej:
                self.gate.drop(rej, robot or "?", topic)
            except BadMessage as exc:
                self.gate.drop(Rejected("malformed", str(exc)), robot or "?", topic)
            except Exception as exc:  # noqa: BLE001 - a message must never take the server down
                self.gate.drop(Rejected("error", f"{type(exc).__name__}: {exc}"), robot or "?", topic)

    def _now(self) -> float:
        return self.server.clock.now()

    def _on_pose(self, robot: str, msg) -> None:
        check_frame(msg.header, "map")
        pose = pose_from_msg(msg.pose)
        self.gate.point(pose.x, pose.y, "pose")
        now = self._now()
        self.server.observe(robot, PoseEstimate(pose, now), [], [], [])
        if self.run_log is not None:
            self.run_log.pose(robot, now, pose, None)

    def _on_fov(self, robot: str, msg) -> None:
        self.gate.count(len(msg.markers), 4, "FoVs")
        fovs = fovs_from_markers(msg)
        for f in fovs:
            self.gate.fov(robot, f)
        self.server.observe(robot, None, fovs, [], [])

    def _on_regions(self, robot: str, msg) -> None:
        self.gate.count(len(msg.markers), self.gate.limits.max_regions, "regions")
        regions = regions_from_markers(msg)
        for r in regions:
            self.gate.point(r.x, r.y, f"region {r.id}")
        self.server.observe(robot, None, [], regions, [])
        self.status_dirty = True

    def _on_detections(self, _robot, msg) -> None:
        self.gate.count(len(msg.markers), self.gate.limits.max_detections, "detections")
        dets = detections_from_markers(msg)
        for d in dets:
            self.gate.robot(d.robot)
            self.gate.point(d.x, d.y, f"detection of {d.target}")
        for robot in {d.robot for d in dets}:
            self.gate.rate(robot, "detections")
        before = len(self.server.found_targets())
        now = self._now()
        for d in dets:
            d = Detection(d.target, d.x, d.y, now, d.robot, d.confidence)
            self.server.observe(d.robot, None, [], [], [d])
            if self.run_log is not None:
                self.run_log.detection(d)
        if len(self.server.found_targets()) != before:
            self.status_dirty = True

    def _on_request(self, _robot, msg) -> None:
        if len(msg.data) > self.gate.limits.max_request_bytes:
            raise Rejected("too_large", f"request of {len(msg.data)} bytes")
        try:
            req = json.loads(msg.data)
        except ValueError as exc:
            raise Rejected("malformed", f"request is not JSON ({exc})") from None
        if not isinstance(req, dict):
            raise Rejected("malformed", "request is not a JSON object")
        robot = self.gate.robot(req.get("robot"))
        self.gate.rate(robot, "request")
        op = req.get("op")
        if op not in OPS:
            raise Rejected("bad_request", f"unknown op {str(op)[:40]!r}; expected one of {list(OPS)}")
        getattr(self, f"_op_{op}")(robot, req)
        self.status_dirty = True

    def _op_offer_region(self, robot: str, req: dict) -> None:
        seq, pose = req.get("seq"), req.get("pose")
        if not isinstance(seq, int) or not (isinstance(pose, list) and len(pose) == 3
                                            and all(isinstance(v, (int, float)) for v in pose)):
            raise Rejected("bad_request", "offer_region needs an int 'seq' and 'pose': [x, y, yaw]")
        self.gate.point(float(pose[0]), float(pose[1]), "offer_region pose")
        if not math.isfinite(pose[2]):
            raise Rejected("non_finite", "offer_region yaw")
        pw = self.server.offer_region(robot, Pose2D(float(pose[0]), float(pose[1]), float(pose[2])))
        self._pw_pub[robot].publish(priority_marker(seq, pw.region_id if pw else None, pw.pose if pw else None,
                                                    self._now()))
        if pw is not None and self.run_log is not None:
            self.run_log.priority_waypoint(robot, self._now(), pw.region_id, pw.pose)

    def _op_release_region(self, robot: str, req: dict) -> None:
        region, inspected = req.get("region"), req.get("inspected", False)
        if not isinstance(region, str) or len(region) > 64 or not isinstance(inspected, bool):
            raise Rejected("bad_request", "release_region needs 'region' (str) and 'inspected' (bool)")
        self.server.release_region(robot, region, inspected)

    def _op_report_failure(self, robot: str, req: dict) -> None:
        try:
            reason = FailureReason(req.get("reason"))
        except ValueError:
            raise Rejected("bad_request", f"unknown failure reason {str(req.get('reason'))[:40]!r}") from None
        self.server.report_failure(robot, reason)

    def _op_request_replan(self, robot: str, req: dict) -> None:
        robots = req.get("robots")
        if robots is not None:
            if not isinstance(robots, list):
                raise Rejected("bad_request", "request_replan 'robots' must be a list or null")
            robots = [self.gate.robot(r) for r in robots]
        self.server.request_replan(robots)

    # -- publishing ----------------------------------------------------------------------------------
    def periodic(self, heartbeats: bool = True) -> None:
        """Heartbeats, new plans, and the team-wide topics at their periods (call often, under ``ros.lock``).

        ``heartbeats=False`` once the mission is over: robots that have gone quiet are not failures then."""
        now, wall = self._now(), time.monotonic()
        if heartbeats:
            for name in self.server.check_heartbeats(now):
                self.status_dirty = True
                self.ros.log(f"{name}: no heartbeat for {self.server.config.heartbeat_timeout:g} s (comms lost)",
                             "error")
        republish = wall >= self._next["plans"]      # plans again now and then: a lost late-join costs no robot
        if republish:
            self._next["plans"] = wall + self.config.plan_period
        for name, pub in self._plan_pub.items():
            v = self.server.plan_version(name)
            if self._versions.get(name) != v or republish:
                changed = self._versions.get(name) != v
                self._versions[name] = v
                plan = self.server.plan_for(name)
                pub.publish(path_msg(plan, now))
                if changed and self.run_log is not None:
                    self.run_log.plan(name, now, plan)
                self.status_dirty = self.status_dirty or changed
        if self.status_dirty or wall >= self._next["status"]:
            self._next["status"] = wall + self.config.status_period
            self.status_dirty = False
            self._status_pub.publish(self.String(data=json.dumps(self.status())))
        if wall >= self._next["map"]:
            self._next["map"] = wall + self.config.map_period
            sm, grid = self.server.search_map, self.server.grid
            self._map_pub.publish(occupancy_grid_msg(sm.to_occupancy_data(), grid.resolution, grid.origin, now))
            self._regions_pub.publish(region_markers(self.server.regions(), now))
            if self.run_log is not None:
                self.run_log.entropy(now, self.server.entropy())
                self.run_log.search_map(now, sm.to_occupancy_data(), grid.resolution, grid.origin)
                self.run_log.regions(now, self.server.regions())
        if wall >= self._next["discovery"]:
            self._next["discovery"] = wall + self.config.discovery_period
            self._check_unknown_publishers()

    def _check_unknown_publishers(self) -> None:
        """A /<name>/pose topic of a robot that is not in the mission is logged and counted once per name."""
        team = set(self.server.robots)
        for topic, _types in self.ros.node.get_topic_names_and_types():
            parts = topic.strip("/").split("/")
            if len(parts) == 2 and parts[1] in ("pose", "fov") and parts[0] not in team:
                if parts[0] not in self.unknown_publishers and self.ros.node.count_publishers(topic) > 0:
                    self.unknown_publishers.add(parts[0])
                    self.gate.drop(Rejected("unknown_robot", f"'{parts[0]}' publishes {topic} but is not in the "
                                                             "mission; ignored"), parts[0], topic)

    def status(self) -> dict[str, Any]:
        s = self.server
        return {"t": self._now(), "done": bool(s.done()), "total": s.targets_total,
                "found": {t: {"robot": d.robot, "x": d.x, "y": d.y, "t": d.stamp} for t, d in
                          s.found_targets().items()},
                "failed": {n: str(r.reason) for n, r in s.robots.items() if r.failed},
                "plan_versions": {n: s.plan_version(n) for n in s.robots},
                "entropy": float(s.entropy()), "regions": len(s.regions()), **self.gate.counters()}


def _same_plan(a, b) -> bool:
    return len(a.waypoints) == len(b.waypoints) and all(
        abs(p.x - q.x) < 1e-9 and abs(p.y - q.y) < 1e-9 and abs(p.yaw - q.yaw) < 1e-9
        for p, q in zip(a.waypoints, b.waypoints))


class RemoteServer(Transport):
    """A robot's view of the networked server, with the SearchServer methods the executive calls.

    Non-blocking: ``offer_region`` sends a request and returns None; the server's reply is returned by a
    later call (the waypoint manager asks at every localization step). The seen layers (for the
    robot's region tracker and the waypoint manager's skip of observed waypoints) come from a local
    search map fed with this robot's FoVs and its teammates' (``/<mate>/fov``).
    """

    def __init__(self, ros, robot: str, team: list[str], grid, search_map, clock, heartbeat_timeout: float = 5.0,
                 offer_timeout: float = 2.0):
        from geometry_msgs.msg import PoseStamped
        from nav_msgs.msg import OccupancyGrid, Path
        from std_msgs.msg import String
        from visualization_msgs.msg import Marker, MarkerArray

        from .ros_node import reliable_latched

        self.ros, self.name, self.team, self.clock = ros, robot, list(team), clock
        self.grid, self.search_map = grid, search_map
        self.config = SimpleNamespace(heartbeat_timeout=heartbeat_timeout)
        self.offer_timeout = offer_timeout
        self.String = String
        node = ros.node
        self._pose_pub = node.create_publisher(PoseStamped, robot_topic(robot, "pose"), 10)
        self._fov_pub = node.create_publisher(MarkerArray, robot_topic(robot, "fov"), 10)
        self._regions_pub = node.create_publisher(MarkerArray, robot_topic(robot, "inspection_regions"), 10)
        self._det_pub = node.create_publisher(MarkerArray, "/detections", 10)
        self._req_pub = node.create_publisher(String, REQUEST_TOPIC, 50)
        node.create_subscription(Path, robot_topic(robot, "global_plan"), self._on_plan, reliable_latched())
        node.create_subscription(Marker, robot_topic(robot, "priority_waypoint"), self._on_priority, 10)
        node.create_subscription(String, STATUS_TOPIC, self._on_status, reliable_latched())
        node.create_subscription(MarkerArray, "/inspection_regions", self._on_team_regions, reliable_latched())
        node.create_subscription(OccupancyGrid, "/search_map", self._on_map, reliable_latched())
        for mate in self.team:
            if mate != robot:    # teammates' FoVs too: the local seen layers then match the server's
                node.create_subscription(MarkerArray, robot_topic(mate, "fov"), self._on_mate_fov, 10)
        self._plan = None
        self._version = 0
        self._status: dict[str, Any] = {}
        self._team_regions: list = []
        self._seq = 0
        self._pending: tuple[int, float] | None = None      # (seq, sent at)
        self._replies: dict[int, tuple[float, str | None, Pose2D | None]] = {}
        self._last_regions: list | None = None
        self.map_data = None
        self.bad_messages = 0

    # -- incoming ------------------------------------------------------------------------------------
    def _on_plan(self, msg) -> None:
        try:
            plan = plan_from_path(msg)
        except BadMessage as exc:
            self.bad_messages += 1
            self.ros.log(f"{self.name}: dropped a bad global plan ({exc})", "warn")
            return
        with self.ros.lock:
            if self._plan is None or not _same_plan(self._plan, plan):   # the server republishes plans
                self._plan, self._version = plan, self._version + 1

    def _on_priority(self, msg) -> None:
        from visualization_msgs.msg import Marker

        try:
            pose = pose_from_msg(msg.pose) if msg.action == Marker.ADD else None
        except BadMessage:
            self.bad_messages += 1
            return
        with self.ros.lock:
            self._replies[int(msg.id)] = (time_from_msg(msg.header.stamp), msg.text if pose else None, pose)

    def _on_status(self, msg) -> None:
        try:
            status = json.loads(msg.data)
        except ValueError:
            self.bad_messages += 1
            return
        with self.ros.lock:
            self._status = status if isinstance(status, dict) else {}

    def _on_team_regions(self, msg) -> None:
        try:
            regions = regions_from_markers(msg)
        except BadMessage:
            self.bad_messages += 1
            return
        with self.ros.lock:
            self._team_regions = regions

    def _on_mate_fov(self, msg) -> None:
        try:
            fovs = fovs_from_markers(msg)
        except BadMessage:
            self.bad_messages += 1
            return
        with self.ros.lock:
            for f in fovs[:4]:
                self.search_map.update(f)

    def _on_map(self, msg) -> None:
        try:
            data = grid_from_msg(msg)[0]
        except BadMessage:
            self.bad_messages += 1
            return
        with self.ros.lock:
            self.map_data = data

    # -- what the executive calls ----------------------------------------------------------------------
    def observe(self, robot, estimate, fovs, regions, detections) -> None:
        now = self.clock.now()
        if estimate is not None:
            pose = estimate.pose if isinstance(estimate, PoseEstimate) else estimate
            self._pose_pub.publish(pose_stamped(pose, now))
        if fovs:
            self._fov_pub.publish(fov_markers(list(fovs), now))
            with self.ros.lock:
                for f in fovs:
                    self.search_map.update(f)
        if regions or self._last_regions:
            self._regions_pub.publish(region_markers(list(regions or []), now))
            self._last_regions = list(regions or [])
        if detections:
            self._det_pub.publish(detection_markers(list(detections)))

    def _request(self, op: str, **fields) -> None:
        self._req_pub.publish(self.String(data=json.dumps({"robot": self.name, "op": op, **fields})))

    def plan(self, robot):
        return self.plan_version(robot), self.plan_for(robot)

    def plan_for(self, robot: str):
        with self.ros.lock:
            return self._plan

    def plan_version(self, robot: str) -> int:
        with self.ros.lock:
            return self._version

    def has_plan(self) -> bool:
        return self.plan_for(self.name) is not None

    def offer_region(self, robot: str, pose: Pose2D) -> PriorityWaypoint | None:
        now = time.monotonic()
        with self.ros.lock:
            pending = self._pending
            reply = self._replies.pop(pending[0], None) if pending else None
            stale = [r[1] for r in self._replies.values() if r[1] is not None]
            self._replies.clear()
        for region in stale:   # a late reply to a request given up on: hand its claim back
            self.release_region(robot, region, False)
        with self.ros.lock:
            if reply is not None:
                self._pending = None
                if reply[1] is not None and reply[2] is not None:
                    return PriorityWaypoint(reply[1], reply[2])
                return None
            if pending is not None and now - pending[1] < self.offer_timeout:
                return None
            self._seq += 1
            self._pending = (self._seq, now)
            seq = self._seq
        self._request("offer_region", seq=seq, pose=[pose.x, pose.y, pose.yaw])
        return None

    def release_region(self, robot: str, region_id: str, inspected: bool) -> None:
        self._request("release_region", region=str(region_id), inspected=bool(inspected))

    def report_failure(self, robot: str, reason: FailureReason) -> None:
        self._request("report_failure", reason=str(FailureReason(reason)))

    def request_replan(self, robots: list[str] | None = None) -> dict:
        self._request("request_replan", robots=robots)
        return {}

    def status(self) -> dict[str, Any]:
        with self.ros.lock:
            return dict(self._status)

    def done(self) -> bool:
        return bool(self.status().get("done", False))

    def found_targets(self) -> dict[str, Detection]:
        found = self.status().get("found", {}) or {}
        return {t: Detection(t, float(d["x"]), float(d["y"]), float(d["t"]), str(d["robot"]))
                for t, d in found.items()}

    @property
    def targets_total(self) -> int:
        return int(self.status().get("total", 0))

    def healthy_robots(self) -> list[str]:
        failed = self.status().get("failed", {}) or {}
        return [n for n in self.team if n not in failed]

    @property
    def robots(self) -> dict[str, SimpleNamespace]:
        failed = self.status().get("failed", {}) or {}
        return {n: SimpleNamespace(name=n, failed=n in failed,
                                   reason=FailureReason(failed[n]) if n in failed else None) for n in self.team}

    def check_heartbeats(self, now: float | None = None) -> list[str]:
        return []    # the server watches heartbeats

    def camera_seen(self, xy):
        with self.ros.lock:
            return self.search_map.camera_seen_at(xy)

    def entropy(self) -> float:
        return float(self.status().get("entropy", float("nan")))

    def regions(self) -> list:
        with self.ros.lock:
            return list(self._team_regions)
