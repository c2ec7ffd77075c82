"""Write a RunLog as a rosbag2 bag in MCAP storage with standard ROS 2 (Jazzy) message types.

Topics: ``/<robot>/pose`` geometry_msgs/PoseStamped, ``/<robot>/scan`` sensor_msgs/LaserScan (frame
``<robot>/laser``), ``/<robot>/global_plan`` nav_msgs/Path, ``/<robot>/priority_waypoint``
visualization_msgs/Marker (ARROW at the viewpoint, ``text`` = region id), ``/search_map`` and ``/map``
(the static occupancy of the world) nav_msgs/OccupancyGrid, ``/inspection_regions``
visualization_msgs/MarkerArray (one SPHERE per region, ``ns`` = "regions", a stable ``id`` per region,
``text`` = "<id> <state>", a DELETE when the region is gone), ``/detections`` visualization_msgs/MarkerArray
(one TEXT_VIEW_FACING marker per detection at the estimated target position, ``ns`` = target id,
``text`` = "<target> by <robot>", stamped at the detection time), ``/entropy`` std_msgs/Float64, and
for RViz and Foxglove to place everything: ``/tf`` (map -> <robot>/odom -> <robot>/base_link from the
estimate, the odometry frame held at map; map -> <robot>/base_link_true from the simulator's truth),
``/tf_static`` (<robot>/base_link -> <robot>/laser and <robot>/camera) and ``/clock``. Latched topics
are recorded with their QoS (reliable, transient local), so a player replays them to late joiners.
Standard tools (ros2 bag, Foxglove) open it without our code. Written with the ``rosbags`` library,
no ROS install needed.
"""

from __future__ import annotations

import math
import shutil
from pathlib import Path

import numpy as np
from rosbags.interfaces import Qos, QosDurability, QosHistory, QosLiveliness, QosReliability, QosTime
from rosbags.rosbag2 import CompressionFormat, CompressionMode, StoragePlugin, Writer
from rosbags.typesys import Stores, get_typestore

from ..geometry import Pose2D
from ..maps.convert import rasterize
from .run_log import MapSnapshot, RunLog

FRAME = "map"
_TS = None

LATCHED = ("/map", "/tf_static", "/search_map", "/inspection_regions")   # and every /<robot>/global_plan
REGION_NS = "regions"
MARKER_ADD, MARKER_DELETE = 0, 2
STATE_COLORS = {"open": (1.0, 0.6, 0.0), "claimed": (0.9, 0.1, 0.6), "inspected": (0.2, 0.7, 0.2),
                "expired": (0.5, 0.5, 0.5), "no_viewpoint": (0.3, 0.3, 0.3)}


def typestore():
    """The ROS 2 Jazzy type store (cached)."""
    global _TS
    if _TS is None:
        _TS = get_typestore(Stores.ROS2_JAZZY)
    return _TS


class _Msgs:
    """Constructors of the standard messages we write."""

    def __init__(self):
        ts = typestore()
        self.T = ts.types
        self.ts = ts

    def time(self, t: float):
        t = max(0.0, float(t))
        sec = int(math.floor(t))
        return self.T["builtin_interfaces/msg/Time"](sec=sec, nanosec=int(round((t - sec) * 1e9)) % 1_000_000_000)

    def header(self, t: float, frame: str = FRAME):
        return self.T["std_msgs/msg/Header"](stamp=self.time(t), frame_id=frame)

    def pose(self, x: float, y: float, yaw: float, z: float = 0.0):
        T = self.T
        return T["geometry_msgs/msg/Pose"](
            position=T["geometry_msgs/msg/Point"](x=float(x), y=float(y), z=float(z)),
            orientation=T["geometry_msgs/msg/Quaternion"](x=0.0, y=0.0, z=math.sin(yaw / 2), w=math.cos(yaw / 2)))

    def pose_stamped(self, t: float, p: Pose2D):
        return self.T["geometry_msgs/msg/PoseStamped"](header=self.header(t), pose=self.pose(p.x, p.y, p.yaw))

    def laser_scan(self, t: float, scan, frame: str):
        ranges = np.asarray(scan.ranges, dtype=np.float32)
        inten = np.zeros(0, np.float32) if scan.intensities is None else np.asarray(scan.intensities, np.float32)
        return self.T["sensor_msgs/msg/LaserScan"](
            header=self.header(t, frame), angle_min=float(scan.angle_min), angle_max=float(scan.angle_max),
            angle_increment=float(scan.angle_increment), time_increment=float(scan.time_increment),
            scan_time=float(scan.scan_time), range_min=float(scan.range_min), range_max=float(scan.range_max),
            ranges=ranges, intensities=inten)

    def path(self, t: float, plan):
        pts = np.asarray(getattr(plan, "path", np.zeros((0, 2))), dtype=float).reshape(-1, 2)
        poses, yaw = [], 0.0
        for i, (x, y) in enumerate(pts):
            if i + 1 < len(pts):             # heading of the leg ahead; the last pose keeps the last leg's
                yaw = math.atan2(pts[i + 1][1] - y, pts[i + 1][0] - x)
            poses.append(self.T["geometry_msgs/msg/PoseStamped"](header=self.header(t), pose=self.pose(x, y, yaw)))
        return self.T["nav_msgs/msg/Path"](header=self.header(t), poses=poses)

    def occupancy_grid(self, snap):
        h, w = snap.data.shape
        o = snap.origin
        info = self.T["nav_msgs/msg/MapMetaData"](map_load_time=self.time(snap.t), resolution=float(snap.resolution),
                                                  width=int(w), height=int(h), origin=self.pose(o.x, o.y, o.yaw))
        return self.T["nav_msgs/msg/OccupancyGrid"](header=self.header(snap.t), info=info,
                                                    data=np.ascontiguousarray(snap.data, dtype=np.int8).ravel())

    def transform(self, t: float, parent: str, child: str, p: Pose2D):
        T = self.T
        return T["geometry_msgs/msg/TransformStamped"](
            header=self.header(t, parent), child_frame_id=child,
            transform=T["geometry_msgs/msg/Transform"](
                translation=T["geometry_msgs/msg/Vector3"](x=float(p.x), y=float(p.y), z=0.0),
                rotation=T["geometry_msgs/msg/Quaternion"](x=0.0, y=0.0, z=math.sin(p.yaw / 2),
                                                           w=math.cos(p.yaw / 2))))

    def tf(self, transforms):
        return self.T["tf2_msgs/msg/TFMessage"](transforms=transforms)

    def clock(self, t: float):
        return self.T["rosgraph_msgs/msg/Clock"](clock=self.time(t))

    def float64(self, v: float):
        return self.T["std_msgs/msg/Float64"](data=float(v))

    def marker(self, t: float, ns: str, mid: int, mtype: int, x: float, y: float, color, scale: float, text: str = "",
               yaw: float = 0.0, action: int = MARKER_ADD):
        T = self.T
        return T["visualization_msgs/msg/Marker"](
            header=self.header(t), ns=ns, id=int(mid), type=int(mtype), action=int(action),
            pose=self.pose(x, y, yaw),
            scale=T["geometry_msgs/msg/Vector3"](x=scale, y=scale, z=scale),
            color=T["std_msgs/msg/ColorRGBA"](r=float(color[0]), g=float(color[1]), b=float(color[2]), a=1.0),
            lifetime=T["builtin_interfaces/msg/Duration"](sec=0, nanosec=0), frame_locked=False, points=[], colors=[],
            texture_resource="", texture=T["sensor_msgs/msg/CompressedImage"](
                header=self.header(t), format="", data=np.zeros(0, np.uint8)),
            uv_coordinates=[], text=text, mesh_resource="",
            mesh_file=T["visualization_msgs/msg/MeshFile"](filename="", data=np.zeros(0, np.uint8)),
            mesh_use_embedded_materials=False)

    def marker_array(self, markers):
        return self.T["visualization_msgs/msg/MarkerArray"](markers=markers)


_NEVER = QosTime(sec=0, nsec=0)
LATCHED_QOS = Qos(history=QosHistory.KEEP_LAST, depth=1, reliability=QosReliability.RELIABLE,
                  durability=QosDurability.TRANSIENT_LOCAL, deadline=_NEVER, lifespan=_NEVER,
                  liveliness=QosLiveliness.AUTOMATIC, liveliness_lease_duration=_NEVER,
                  avoid_ros_namespace_conventions=False)


def _static_map(log: RunLog):
    """The world's static occupancy as a MapSnapshot at the search map's resolution (None without a world)."""
    world = log.world
    if world is None or not (hasattr(world, "static_grid") or hasattr(world, "map")):
        return None
    res = log.maps[0].resolution if log.maps else 0.1
    grid = world.static_grid(res) if hasattr(world, "static_grid") else rasterize(world.map, res)
    return MapSnapshot(0.0, np.asarray(grid.data, dtype=np.int8), float(grid.resolution), grid.origin)


def write_bag(bag_dir: str | Path, log: RunLog, compress: bool = True) -> Path:
    """Write ``log`` as a rosbag2 (MCAP) directory at ``bag_dir`` (replaced if it exists).

    ``compress``: zstd-compressed MCAP chunks (what ``ros2 bag record --storage-preset-profile zstd_fast``
    writes; every MCAP reader handles it); search-map snapshots shrink about 50x.
    """
    bag_dir = Path(bag_dir)
    if bag_dir.exists():
        shutil.rmtree(bag_dir)
    bag_dir.parent.mkdir(parents=True, exist_ok=True)
    m = _Msgs()
    ts = m.ts
    messages: list[tuple[int, str, str, object]] = []  # (ns, topic, type, msg)

    def add(t: float, topic: str, mtype: str, msg) -> None:
        messages.append((int(round(max(0.0, t) * 1e9)), topic, mtype, msg))

    origin = Pose2D(0.0, 0.0, 0.0)
    clock_times: set[int] = set()
    statics = []
    for robot, tr in log.robots.items():
        base = f"{robot}/base_link"
        statics += [m.transform(0.0, base, f"{robot}/laser", origin), m.transform(0.0, base, f"{robot}/camera", origin)]
        for p in tr.poses:
            add(p.t, f"/{robot}/pose", "geometry_msgs/msg/PoseStamped", m.pose_stamped(p.t, p.estimate))
            frames = [m.transform(p.t, FRAME, f"{robot}/odom", origin),
                      m.transform(p.t, f"{robot}/odom", base, p.estimate)]
            if p.truth is not None:
                frames.append(m.transform(p.t, FRAME, f"{robot}/base_link_true", p.truth))
            add(p.t, "/tf", "tf2_msgs/msg/TFMessage", m.tf(frames))
            clock_times.add(int(round(max(0.0, p.t) * 1e9)))
        for t, scan in tr.scans:
            add(t, f"/{robot}/scan", "sensor_msgs/msg/LaserScan", m.laser_scan(t, scan, f"{robot}/laser"))
        for t, plan in tr.plans:
            add(t, f"/{robot}/global_plan", "nav_msgs/msg/Path", m.path(t, plan))
        for i, pw in enumerate(tr.priority_waypoints):
            x, y, yaw = pw["pose"]
            add(pw["t"], f"/{robot}/priority_waypoint", "visualization_msgs/msg/Marker",
                m.marker(pw["t"], "priority_waypoint", i, 0, x, y, (1.0, 0.0, 1.0), 0.5, pw["region_id"], yaw=yaw))
    if statics:
        add(0.0, "/tf_static", "tf2_msgs/msg/TFMessage", m.tf(statics))
    for ns in sorted(clock_times):
        messages.append((ns, "/clock", "rosgraph_msgs/msg/Clock", m.clock(ns * 1e-9)))
    static = _static_map(log)
    if static is not None:
        add(0.0, "/map", "nav_msgs/msg/OccupancyGrid", m.occupancy_grid(static))
    for snap in log.maps:
        add(snap.t, "/search_map", "nav_msgs/msg/OccupancyGrid", m.occupancy_grid(snap))
    ids: dict[str, int] = {}
    shown: set[str] = set()
    for snap in log.region_snapshots:
        markers, now = [], set()
        for r in snap.regions:
            mid = ids.setdefault(r["id"], len(ids))      # one id per region for the whole bag
            now.add(r["id"])
            markers.append(m.marker(snap.t, REGION_NS, mid, 2, r["x"], r["y"],
                                    STATE_COLORS.get(r["state"], (0.0, 0.0, 1.0)), 0.3, f"{r['id']} {r['state']}"))
        for gone in sorted(shown - now):                 # retired regions: deleted, not left on screen
            markers.append(m.marker(snap.t, REGION_NS, ids[gone], 2, 0.0, 0.0, (0.0, 0.0, 0.0), 0.3,
                                    action=MARKER_DELETE))
        shown = now
        add(snap.t, "/inspection_regions", "visualization_msgs/msg/MarkerArray", m.marker_array(markers))
    for i, d in enumerate(log.detections):
        mk = m.marker(d.stamp, d.target, i, 9, d.x, d.y, (0.1, 0.3, 1.0), 0.4, f"{d.target} by {d.robot}")
        add(d.stamp, "/detections", "visualization_msgs/msg/MarkerArray", m.marker_array([mk]))
    for t, h in log.entropies:
        add(t, "/entropy", "std_msgs/msg/Float64", m.float64(h))

    messages.sort(key=lambda e: e[0])
    writer = Writer(bag_dir, version=9, storage_plugin=StoragePlugin.MCAP)
    if compress:
        writer.set_compression(CompressionMode.STORAGE, CompressionFormat.ZSTD)  # zstd MCAP chunks
    with writer:
        conns = {}
        for _, topic, mtype, _msg in messages:
            if topic not in conns:
                latched = topic in LATCHED or topic.endswith("/global_plan")
                conns[topic] = writer.add_connection(topic, mtype, typestore=ts,
                                                     offered_qos_profiles=[LATCHED_QOS] if latched else [])
        for stamp, topic, mtype, msg in messages:
            writer.write(conns[topic], stamp, ts.serialize_cdr(msg, mtype))
    return bag_dir
