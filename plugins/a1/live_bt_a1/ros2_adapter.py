"""The A1 base over ROS 2: geometry_msgs/Twist on ``cmd_vel``, nav_msgs/Odometry from ``odom``.

rclpy is imported only when this adapter is chosen; without it the error says what to install. The
node runs in its own rclpy context and is spun without blocking from ``poll`` (driven by the mission
clock). Fresh odometry is the base's heartbeat; an optional std_msgs/Bool topic reports a fall.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

from .base_adapter import BaseAdapter, BaseStatus, Odometry
from .config import from_mapping, positive

INSTALL_HINT = ("the A1 ROS 2 adapter needs rclpy with geometry_msgs and nav_msgs: pip install 'live-bt[ros]' "
                "(or source a ROS 2 Jazzy install)")


@dataclass
class Ros2Config:
    """Topic names (relative names resolve under ``namespace``), node name, and the odometry timeout."""

    cmd_vel: str = "cmd_vel"
    odom: str = "odom"
    fall_topic: str | None = None     # std_msgs/Bool, true = the base fell (or has a terminal fault)
    namespace: str = ""
    node_name: str = "live_bt_a1"
    heartbeat_timeout: float = 0.5    # s without odometry -> link lost (robot stopped)
    qos_depth: int = 10
    domain_id: int | None = None

    def __post_init__(self):
        positive("ros2", "heartbeat_timeout", self.heartbeat_timeout, ceiling=2.0)
        for key in ("cmd_vel", "odom", "node_name"):
            if not isinstance(getattr(self, key), str) or not getattr(self, key):
                raise ValueError(f"A1 'ros2.{key}' must be a non-empty string")

    @classmethod
    def from_dict(cls, data: dict[str, Any] | None) -> Ros2Config:
        return from_mapping(cls, data, "ros2")


def _import_ros():
    try:
        import rclpy
        from geometry_msgs.msg import Twist
        from nav_msgs.msg import Odometry as OdometryMsg
        from rclpy.executors import SingleThreadedExecutor
        from std_msgs.msg import Bool
    except ImportError as exc:
        raise ImportError(f"{INSTALL_HINT} ({exc})") from exc
    return rclpy, Twist, OdometryMsg, Bool, SingleThreadedExecutor


def yaw_from_quaternion(x: float, y: float, z: float, w: float) -> float:
    return math.atan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z))


class Ros2BaseAdapter(BaseAdapter):
    """Host side of the A1 over ROS 2 topics (non-blocking; ``poll`` spins the node once with zero timeout)."""

    def __init__(self, config: Ros2Config | None = None, context: Any = None):
        self.config = c = config or Ros2Config()
        rclpy, Twist, OdometryMsg, Bool, Executor = _import_ros()
        self._Twist = Twist
        self._rcl_context = rclpy.Context()
        kwargs = {} if c.domain_id is None else {"domain_id": int(c.domain_id)}
        rclpy.init(context=self._rcl_context, **kwargs)
        self.node = rclpy.create_node(c.node_name, namespace=c.namespace or None, context=self._rcl_context)
        self._pub = self.node.create_publisher(Twist, c.cmd_vel, c.qos_depth)
        self._sub = self.node.create_subscription(OdometryMsg, c.odom, self._on_odom, c.qos_depth)
        self._fall_sub = None
        if c.fall_topic:
            self._fall_sub = self.node.create_subscription(Bool, c.fall_topic, self._on_fall, c.qos_depth)
        self._executor = Executor(context=self._rcl_context)
        self._executor.add_node(self.node)
        self._now = 0.0
        self._odom: Odometry | None = None
        self._fell = False
        self.malformed = 0
        self.received = 0
        self._callbacks = 0

    def _on_odom(self, msg) -> None:
        self._callbacks += 1
        p, q, t = msg.pose.pose.position, msg.pose.pose.orientation, msg.twist.twist
        vals = (p.x, p.y, q.x, q.y, q.z, q.w, t.linear.x, t.linear.y, t.angular.z)
        if not all(math.isfinite(v) for v in vals) or abs(q.x * q.x + q.y * q.y + q.z * q.z + q.w * q.w - 1) > 0.1:
            self.malformed += 1
            return
        self.received += 1
        self._odom = Odometry(p.x, p.y, yaw_from_quaternion(q.x, q.y, q.z, q.w), t.linear.x, t.linear.y,
                              t.angular.z, stamp=self._now)

    def _on_fall(self, msg) -> None:
        self._callbacks += 1
        self._fell = self._fell or bool(msg.data)

    def poll(self, now: float) -> None:
        self._now = now
        for _ in range(100):  # bounded: take what is queued, never wait
            before = self._callbacks
            self._executor.spin_once(timeout_sec=0.0)
            if self._callbacks == before:
                break

    def send_velocity(self, vx: float, vy: float, wz: float, now: float, estop: bool = False) -> None:
        msg = self._Twist()
        if not estop:
            msg.linear.x, msg.linear.y, msg.angular.z = float(vx), float(vy), float(wz)
        self._pub.publish(msg)

    def odometry(self) -> Odometry | None:
        return self._odom

    def status(self) -> BaseStatus | None:
        return BaseStatus("FALLEN", stamp=self._now) if self._fell else None

    def link_alive(self, now: float) -> bool:
        return self._odom is not None and now - self._odom.stamp <= self.config.heartbeat_timeout

    def counters(self) -> dict[str, int]:
        return {"rx_odom": self.received, "malformed": self.malformed}

    def close(self) -> None:
        try:
            self._executor.shutdown()
            self.node.destroy_node()
        finally:
            if self._rcl_context.ok():
                self._rcl_context.shutdown()
