"""The search server over ROS 2, server side: ``ServerNode`` serves a SearchServer to the robot processes.

The topics are listed in server_topics.py. The server reads only signed requests (team_auth.py): a
robot's observations come in its ``observe`` requests, not from its display topics. Every request
passes the signature check and a MessageGate (validation.py) first: a bad, hostile or implausible one
is dropped with a log line and counted, never applied. Publishers on a robot's topics other than the
ones it registered are logged and counted as second claimants.
Callbacks run in the node's spin thread under its lock; the owner calls ``periodic()`` under it too.
"""

from __future__ import annotations

import json
import math
import time
from dataclasses import dataclass
from typing import Any

from ..geometry import Pose2D
from ..results.run_log import RunLog
from ..robot import FailureReason, PoseEstimate
from ..team.search_server import SearchServer
from .convert import BadMessage, occupancy_grid_msg, path_msg, priority_marker, region_markers
from .observation_json import (
    detections_from_fields,
    fovs_from_fields,
    node_from_fields,
    pose_from_fields,
    regions_from_fields,
)
from .ros_node import RosNode, gid_hex, reliable_latched
from .server_topics import (
    REQUEST_OPS,
    REQUEST_TOPIC,
    ROBOT_INPUT_LEAVES,
    SEARCH_MAP_TOPIC,
    STATUS_TOPIC,
    TEAM_REGIONS_TOPIC,
    robot_topic,
)
from .team_auth import RequestVerifier
from .validation import GateLimits, MessageGate, Rejected, fov_reach

STATUS_DELETED = 50     # the latest deleted tracks the status lists (a robot's look at one can end)


@dataclass
class ServerTopicsConfig:
    """Publishing periods (s, wall time) of the server's team-wide topics."""

    status_period: float = 0.5
    map_period: float = 1.0
    discovery_period: float = 2.0
    plan_period: float = 2.0


class ServerNode:
    """Serves ``server`` on ``ros`` to the robot processes that sign with ``token``; see the module docstring."""

    def __init__(self, server: SearchServer, ros: RosNode, token: bytes, limits: GateLimits | None = None,
                 config: ServerTopicsConfig | None = None, run_log: RunLog | None = None):
        # the message packages come with the optional ROS extra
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
        self.verifier = RequestVerifier(token, team)
        self._plan_pub: dict[str, Any] = {}  # robot -> its global_plan publisher
        self._pw_pub: dict[str, Any] = {}  # robot -> its priority_waypoint publisher
        self._versions: dict[str, int] = {}  # robot -> plan version last published
        self._pose_at = dict.fromkeys(team, self._now())  # robot -> mission time of its last accepted pose
        self._region_ids: dict[str, set[str]] = {n: set() for n in team}  # region ids each robot has reported
        self.gids: dict[str, set[str]] = {}  # robot -> the publisher GIDs it registered for its topics
        self.foreign: dict[str, set[str]] = {}  # robot -> GIDs of other publishers on its topics (refused)
        for name in team:
            self._plan_pub[name] = node.create_publisher(Path, robot_topic(name, "global_plan"), reliable_latched())
            self._pw_pub[name] = node.create_publisher(Marker, robot_topic(name, "priority_waypoint"), 10)
        node.create_subscription(String, REQUEST_TOPIC, self._on_request, 200)
        self._map_pub = node.create_publisher(OccupancyGrid, SEARCH_MAP_TOPIC, reliable_latched())
        self._regions_pub = node.create_publisher(MarkerArray, TEAM_REGIONS_TOPIC, reliable_latched())
        self._status_pub = node.create_publisher(String, STATUS_TOPIC, reliable_latched())
        self._next = {"status": 0.0, "map": 0.0, "discovery": 0.0, "plans": 0.0}
        self.unknown_publishers: set[str] = set()
        self.status_dirty = True

    # -- receiving ---------------------------------------------------------------------------------
    def _on_request(self, msg: Any) -> None:
        """Apply one signed request if it passes every check; otherwise drop and count it (never raise)."""
        with self.ros.lock:
            robot, op = "?", "request"      # op: what the drop is logged under
            try:
                if len(msg.data) > self.gate.limits.max_request_bytes:
                    raise Rejected("too_large", f"request of {len(msg.data)} bytes")
                try:
                    req = json.loads(msg.data)
                except ValueError as exc:
                    raise Rejected("malformed", f"request is not JSON ({exc})") from None
                if not isinstance(req, dict):
                    raise Rejected("malformed", "request is not a JSON object")
                named = req.get("op")
                if named not in REQUEST_OPS:
                    raise Rejected("bad_request", f"unknown op {str(named)[:40]!r}; expected one of "
                                                  f"{list(REQUEST_OPS)}")
                op = str(named)
                robot = self.verifier.verify(req)
                lim = self.gate.limits
                rate = {"request_replan": (lim.replan_rate, lim.replan_burst),
                        "offer_region": (lim.offer_rate, lim.offer_burst)}.get(op, (None, None))
                self.gate.rate(robot, op, *rate)
                getattr(self, f"_op_{op}")(robot, req)
                self.gate.accept(op)
                if op != "observe":             # an observe marks the status itself when what it shows changed
                    self.status_dirty = True
            except Rejected as rej:
                self.gate.drop(rej, robot, op)
            except BadMessage as exc:
                self.gate.drop(Rejected("malformed", str(exc)), robot, op)
            except Exception as exc:  # noqa: BLE001 - a message must never take the server down
                self.gate.drop(Rejected("error", f"{type(exc).__name__}: {exc}"), robot, op)

    def _now(self) -> float:
        return self.server.clock.now()

    def _op_register(self, robot: str, req: dict) -> None:
        gids = req.get("gids")
        if not (isinstance(gids, list) and len(gids) <= 32 and all(isinstance(g, str) and len(g) <= 64 for g in gids)):
            raise Rejected("bad_request", "register needs 'gids': the publisher GIDs (hex) of the robot's topics")
        if self.gids.get(robot) != set(gids):    # a robot repeats its register until the status lists it
            self.gids[robot] = set(gids)
            self.ros.log(f"{robot} registered (session {req['session']}, {len(gids)} publishers)", "info")

    def _op_observe(self, robot: str, req: dict) -> None:
        """One localization step (observation_json.py): pose, FoVs, regions, detections, each checked."""
        limits, rec = self.gate.limits, self.server.robots[robot]
        now = self._now()
        pose = pose_from_fields(req)
        if pose is not None:
            try:
                self.gate.pose_step(pose, rec.pose, now - self._pose_at[robot], rec.spec.speed)
            except Rejected as rej:   # signed, so the robot is alive: a heartbeat, and nothing else of the step
                self.gate.drop(rej, robot, "observe")
                self.server.observe(robot, None, [], [], [])
                return
        at = pose or rec.pose
        fovs = fovs_from_fields(req, limits.max_fovs)
        for f in fovs:
            self.gate.fov_at(robot, f, at)
        regions = regions_from_fields(req, limits.max_regions)
        dets = detections_from_fields(req, robot, now, limits.max_detections)
        node = node_from_fields(req)
        kept_regions = []
        for r in regions or []:
            try:
                if r.id not in self._region_ids[robot]:
                    self.gate.within(r.x, r.y, at, rec.spec.lidar.range_max, f"new region {r.id}")
                kept_regions.append(r)
            except Rejected as rej:
                self.gate.drop(rej, robot, "observe")
        kept_dets = []
        for d in dets:
            try:
                self.gate.in_view(d.x, d.y, at, rec.spec.camera, f"detection of {d.label}")
                kept_dets.append(d)
            except Rejected as rej:
                self.gate.drop(rej, robot, "observe")
        if regions is not None:
            known = self._region_ids[robot]
            known.update(r.id for r in kept_regions)
            if len(known) > 4 * limits.max_regions:      # bounded: the ids of the latest report only
                known.intersection_update(r.id for r in kept_regions)
        before = len(self.server.confirmed_objects())
        self.server.observe(robot, None if pose is None else PoseEstimate(pose, now), fovs, kept_regions, kept_dets)
        if pose is not None:
            self._pose_at[robot] = now
        if self.run_log is not None:
            self._record_step(robot, now, pose, fovs, kept_dets, node)
        if len(self.server.confirmed_objects()) != before or regions is not None:
            self.status_dirty = True

    def _record_step(self, robot: str, now: float, pose: Pose2D | None, fovs: list, detections: list,
                     node: str | None) -> None:
        """What the run bag shows of an accepted step: the pose, the FoV polygons, detections, the tree node."""
        log = self.run_log
        assert log is not None
        if pose is not None:
            log.pose(robot, now, pose, None)
        if fovs:
            log.fovs(robot, now, fovs)
        for d in detections:
            log.detection(d)
        if node is not None:
            log.active_node(robot, now, node)

    def _op_offer_region(self, robot: str, req: dict) -> None:
        seq, pose = req.get("seq"), req.get("pose")
        if not isinstance(seq, int) or not (isinstance(pose, list) and len(pose) == 3
                                            and all(isinstance(v, (int, float)) for v in pose)):
            raise Rejected("bad_request", "offer_region needs an int 'seq' and 'pose': [x, y, yaw]")
        self.gate.point(float(pose[0]), float(pose[1]), "offer_region pose")
        if not math.isfinite(pose[2]):
            raise Rejected("non_finite", "offer_region yaw")
        offer = self.server.offer_track if _kind(req) == "track" else self.server.offer_region
        pw = offer(robot, Pose2D(float(pose[0]), float(pose[1]), float(pose[2])))
        self._pw_pub[robot].publish(priority_marker(seq, pw.region_id if pw else None, pw.pose if pw else None,
                                                    self._now()))
        if pw is not None and self.run_log is not None:
            self.run_log.priority_waypoint(robot, self._now(), pw.region_id, pw.pose)

    def _op_release_region(self, robot: str, req: dict) -> None:
        region, inspected, halted = req.get("region"), req.get("inspected", False), req.get("halted", False)
        if not isinstance(region, str) or len(region) > 64 or not isinstance(inspected, bool) \
                or not isinstance(halted, bool):
            raise Rejected("bad_request", "release_region needs 'region' (str), 'inspected' (bool) and an optional "
                                          "'halted' (bool)")
        release = self.server.release_track if _kind(req) == "track" else self.server.release_region
        release(robot, region, inspected, halted)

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
        """Publishers on a robot's topics that are not the ones it registered (a second claimant), and
        /<name>/pose topics of robots not in the mission, are logged and counted once per GID or name."""
        team = set(self.server.robots)
        node = self.ros.node
        for topic, _types in node.get_topic_names_and_types():
            parts = topic.strip("/").split("/")
            if len(parts) != 2 or parts[1] not in ROBOT_INPUT_LEAVES:
                continue
            name = parts[0]
            if name not in team:
                if parts[1] in ("pose", "fov") and name not in self.unknown_publishers \
                        and node.count_publishers(topic) > 0:
                    self.unknown_publishers.add(name)
                    self.gate.drop(Rejected("unknown_robot", f"'{name}' publishes {topic} but is not in the "
                                                             "mission; ignored"), name, topic)
                continue
            if name not in self.gids:
                continue                      # not registered yet: its own publishers are not known
            for info in node.get_publishers_info_by_topic(topic):
                gid = gid_hex(info.endpoint_gid)
                if gid not in self.gids[name] and gid not in self.foreign.setdefault(name, set()):
                    self.foreign[name].add(gid)
                    self.gate.drop(Rejected("second_claimant", f"node '{info.node_namespace.rstrip('/')}/"
                                                               f"{info.node_name}' publishes on {name}'s {topic} "
                                                               "(not the publisher that registered as it); "
                                                               "the server does not read it"), name, topic)

    def status(self) -> dict[str, Any]:
        s = self.server
        return {"registered": dict(self.verifier.sessions), "t": self._now(), "done": bool(s.done()),
                "total": s.objects_total,
                "found": {t.id: {"label": t.label, "robot": t.confirmed_by, "x": t.x, "y": t.y, "t": t.confirmed_at}
                          for t in s.confirmed_objects()},
                "deleted": [t.id for t in s.tracks.deleted_tracks()[-STATUS_DELETED:]],
                "failed": {n: str(r.reason) for n, r in s.robots.items() if r.failed},
                "plan_versions": {n: s.plan_version(n) for n in s.robots},
                "entropy": float(s.entropy()), "regions": len(s.regions()), **self.gate.counters()}


def _kind(req: dict) -> str:
    """What an offer / release request is about: ``region`` (the default) or ``track``."""
    kind = req.get("kind", "region")
    if kind not in ("region", "track"):
        raise Rejected("bad_request", f"'kind' must be 'region' or 'track', got {str(kind)[:20]!r}")
    return str(kind)
