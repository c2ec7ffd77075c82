"""Write a RunLog as a rosbag2 bag in MCAP storage with standard ROS 2 (Jazzy) message types.

Topics: ``/<robot>/pose`` geometry_msgs/PoseStamped, ``/<robot>/scan`` sensor_msgs/LaserScan,
``/<robot>/global_plan`` nav_msgs/Path, ``/search_map`` nav_msgs/OccupancyGrid,
``/inspection_regions`` visualization_msgs/MarkerArray (one SPHERE per region, ``ns`` = state,
``text`` = region id), and ``/detections`` visualization_msgs/MarkerArray (one TEXT_VIEW_FACING marker
per detection at the estimated target position, ``ns`` = target id, ``text`` = "<target> by <robot>",
stamped at the detection time). Standard tools (ros2 bag, Foxglove) open it without our code.
Written with the ``rosbags`` library, no ROS install needed.
"""

from __future__ import annotations

import math
import shutil
from pathlib import Path

import numpy as np
from rosbags.rosbag2 import CompressionFormat, CompressionMode, StoragePlugin, Writer
from rosbags.typesys import Stores, get_typestore

from ..geometry import Pose2D
from .run_log import RunLog

FRAME = "map"
_TS = None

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

    def marker(self, t: float, ns: str, mid: int, mtype: int, x: float, y: float, color, scale: float, text: str = ""):
        T = self.T
        return T["visualization_msgs/msg/Marker"](
            header=self.header(t), ns=ns, id=int(mid), type=int(mtype), action=0, pose=self.pose(x, y, 0.0),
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

    for robot, tr in log.robots.items():
        for p in tr.poses:
            add(p.t, f"/{robot}/pose", "geometry_msgs/msg/PoseStamped", m.pose_stamped(p.t, p.estimate))
        for t, scan in tr.scans:
            add(t, f"/{robot}/scan", "sensor_msgs/msg/LaserScan", m.laser_scan(t, scan, f"{robot}/laser"))
        for t, plan in tr.plans:
            add(t, f"/{robot}/global_plan", "nav_msgs/msg/Path", m.path(t, plan))
    for snap in log.maps:
        add(snap.t, "/search_map", "nav_msgs/msg/OccupancyGrid", m.occupancy_grid(snap))
    ids: dict[str, int] = {}
    for snap in log.region_snapshots:
        markers = []
        for r in snap.regions:
            mid = ids.setdefault(r["id"], len(ids))
            markers.append(m.marker(snap.t, r["state"], mid, 2, r["x"], r["y"],
                                    STATE_COLORS.get(r["state"], (0.0, 0.0, 1.0)), 0.3, r["id"]))
        add(snap.t, "/inspection_regions", "visualization_msgs/msg/MarkerArray", m.marker_array(markers))
    for i, d in enumerate(log.detections):
        mk = m.marker(d.stamp, d.target, i, 9, d.x, d.y, (0.1, 0.3, 1.0), 0.4, f"{d.target} by {d.robot}")
        add(d.stamp, "/detections", "visualization_msgs/msg/MarkerArray", m.marker_array([mk]))

    messages.sort(key=lambda e: e[0])
    writer = Writer(bag_dir, version=9, storage_plugin=StoragePlugin.MCAP)
    if compress:
        writer.set_compression(CompressionMode.STORAGE, CompressionFormat.ZSTD)  # zstd MCAP chunks
    with writer:
        conns = {}
        for _, topic, mtype, _msg in messages:
            if topic not in conns:
                conns[topic] = writer.add_connection(topic, mtype, typestore=ts)
        for stamp, topic, mtype, msg in messages:
            writer.write(conns[topic], stamp, ts.serialize_cdr(msg, mtype))
    return bag_dir
