"""The search server over ROS 2, server side: ``ServerNode`` serves a SearchServer to the robot processes.

The topics are listed in server_topics.py. Every message the server receives passes a MessageGate
(validation.py) first: a bad or hostile one is dropped with a log line and counted, never applied.
Callbacks run in the node's spin thread under its lock; the owner calls ``periodic()`` under it too.
"""

from __future__ import annotations

import json
import math
import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

from ..detection import Detection
from ..geometry import Pose2D
from ..results.run_log import RunLog
from ..robot import FailureReason, PoseEstimate
from ..team.search_server import SearchServer
from .convert import (
    BadMessage,
    check_frame,
    detections_from_markers,
    fovs_from_markers,
    occupancy_grid_msg,
    path_msg,
    pose_from_msg,
    priority_marker,
    region_markers,
    regions_from_markers,
)
from .ros_node import RosNode, reliable_latched
from .server_topics import (
    DETECTIONS_TOPIC,
    REQUEST_OPS,
    REQUEST_TOPIC,
    SEARCH_MAP_TOPIC,
    STATUS_TOPIC,
    TEAM_REGIONS_TOPIC,
    robot_topic,
)
from .validation import GateLimits, MessageGate, Rejected, fov_reach


@dataclass
class ServerTopicsConfig:
    """Publishing periods (s, wall time) of the server's team-wide topics."""

    status_period: float = 0.5
    map_period: float = 1.0
    discovery_period: float = 2.0
    plan_period: float = 2.0


class ServerNode:
    """Serves ``server`` on ``ros``; see the module docstring."""

    def __init__(self, server: SearchServer, ros: RosNode, limits: GateLimits | None = None,
                 config: ServerTopicsConfig | None = None, run_log: RunLog | None = None):
        # the message packages come with the optional ROS extra
        from geometry_msgs.msg import PoseStamped
        from nav_msgs.msg import OccupancyGrid, Path
        from std_msgs.msg import String
        from visualization_msgs.msg import Marker, MarkerArray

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
        self._plan_pub: dict[str, Any] = {}  # robot -> its global_plan publisher
        self._pw_pub: dict[str, Any] = {}  # robot -> its priority_waypoint publisher
        self._versions: dict[str, int] = {}  # robot -> plan version last published
        for name in team:
            node.create_subscription(PoseStamped, robot_topic(name, "pose"),
                                     lambda m, n=name: self._guard(n, "pose", self._on_pose, m), 10)
            node.create_subscription(MarkerArray, robot_topic(name, "fov"),
                                     lambda m, n=name: self._guard(n, "fov", self._on_fov, m), 10)
            node.create_subscription(MarkerArray, robot_topic(name, "inspection_regions"),
                                     lambda m, n=name: self._guard(n, "inspection_regions", self._on_regions, m), 10)
            self._plan_pub[name] = node.create_publisher(Path, robot_topic(name, "global_plan"), reliable_latched())
            self._pw_pub[name] = node.create_publisher(Marker, robot_topic(name, "priority_waypoint"), 10)
        node.create_subscription(MarkerArray, DETECTIONS_TOPIC, lambda m: self._guard(None, "detections",
                                                                                   self._on_detections, m), 10)
        node.create_subscription(String, REQUEST_TOPIC, lambda m: self._guard(None, "request", self._on_request, m),
                                 50)
        self._map_pub = node.create_publisher(OccupancyGrid, SEARCH_MAP_TOPIC, reliable_latched())
        self._regions_pub = node.create_publisher(MarkerArray, TEAM_REGIONS_TOPIC, reliable_latched())
        self._status_pub = node.create_publisher(String, STATUS_TOPIC, reliable_latched())
        self._next = {"status": 0.0, "map": 0.0, "discovery": 0.0, "plans": 0.0}
        self.unknown_publishers: set[str] = set()
        self.status_dirty = True

    # -- receiving ---------------------------------------------------------------------------------
    def _guard(self, robot: str | None, topic: str, fn: Callable[[Any, Any], None], msg: Any) -> None:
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
        if op not in REQUEST_OPS:
            raise Rejected("bad_request", f"unknown op {str(op)[:40]!r}; expected one of {list(REQUEST_OPS)}")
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
        value: Any = req.get("reason")  # untrusted: FailureReason refuses what it does not know
        try:
            reason = FailureReason(value)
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
