"""One rclpy node in its own context, spun by an executor in a background thread.

The single place where live_bt starts and stops rclpy: robot plugins, the search server, the
sim-ros bridge and the tests all build their nodes through ``RosNode``. Each node has a private
``rclpy.Context`` so several can live in one process (tests) and closing one does not affect another.
"""

from __future__ import annotations

import os
import threading
from typing import Any

from ..errors import LiveBtError
from . import INSTALL_HINT, RosUnavailableError


def require_rclpy():
    """Import and return rclpy, or raise RosUnavailableError (an ImportError) saying exactly what to install."""
    try:
        # rclpy: imported on use, so live_bt imports without ROS
        import rclpy
        import rclpy.executors  # noqa: F401 - fails early on a half-installed rclpy
    except ImportError as exc:
        raise RosUnavailableError(f"{INSTALL_HINT} ({exc})") from exc
    return rclpy


def reliable_latched(depth: int = 1):
    """QoS for state that late joiners must get: reliable, transient local (like a latched topic)."""
    # rclpy: imported on use, so live_bt imports without ROS
    from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

    return QoSProfile(depth=depth, history=HistoryPolicy.KEEP_LAST, reliability=ReliabilityPolicy.RELIABLE,
                      durability=DurabilityPolicy.TRANSIENT_LOCAL)


def sensor_qos(depth: int = 5):
    """QoS for streams where only the newest message matters (scans, poses): best effort, keep last."""
    # rclpy: imported on use, so live_bt imports without ROS
    from rclpy.qos import HistoryPolicy, QoSProfile, ReliabilityPolicy

    return QoSProfile(depth=depth, history=HistoryPolicy.KEEP_LAST, reliability=ReliabilityPolicy.BEST_EFFORT)


def gid_hex(gid) -> str:
    """A DDS GID (the list of bytes rclpy's TopicEndpointInfo gives) as hex text."""
    return bytes(gid).hex()


class RosNode:
    """``node`` (rclpy Node) in a private context; ``start()`` spins it in a daemon thread, ``close()`` stops it.

    Callbacks run in the spin thread; ``lock`` is there for the state they share with the caller.
    """

    def __init__(self, name: str, namespace: str | None = None, domain_id: int | None = None,
                 parameter_overrides: list | None = None, enclave: str | None = None):
        rclpy = require_rclpy()
        # rclpy: imported on use, so live_bt imports without ROS
        from rclpy.executors import SingleThreadedExecutor

        self.context = rclpy.Context()
        kwargs: dict[str, Any] = {} if domain_id is None else {"domain_id": int(domain_id)}
        if enclave:      # SROS2: rcl finds the enclave's key, certificate and policies in ROS_SECURITY_KEYSTORE
            if not os.environ.get("ROS_SECURITY_KEYSTORE"):
                raise LiveBtError(f"--enclave {enclave}: set ROS_SECURITY_KEYSTORE to the keystore directory "
                                  "(`live-bt keystore DIR MISSION` writes one)")
            kwargs["args"] = ["--ros-args", "--enclave", enclave]
        rclpy.init(context=self.context, **kwargs)
        try:
            self.node = rclpy.create_node(name, namespace=namespace or None, context=self.context,
                                          parameter_overrides=parameter_overrides or [])
            self.executor = SingleThreadedExecutor(context=self.context)
            self.executor.add_node(self.node)
        except Exception as exc:
            self.context.try_shutdown()
            if enclave and "security" in str(exc).lower():
                raise LiveBtError(f"--enclave {enclave}: this ROS 2 middleware cannot enforce SROS2 ({exc}); "
                                  "see docs/ros2.md, threat model") from None
            raise
        self.lock = threading.RLock()
        self._stop = threading.Event()
        self._thread: threading.Thread | None = None
        self.errors = 0  # exceptions raised by callbacks (logged, never fatal)

    def start(self) -> RosNode:
        if self._thread is None:
            self._thread = threading.Thread(target=self._spin, name=f"ros:{self.node.get_name()}", daemon=True)
            self._thread.start()
        return self

    def _spin(self) -> None:
        # rclpy: imported on use, so live_bt imports without ROS
        from rclpy.executors import ExternalShutdownException

        while not self._stop.is_set() and self.context.ok():
            try:
                self.executor.spin_once(timeout_sec=0.05)
            except (ExternalShutdownException, KeyboardInterrupt):
                break
            except Exception as exc:  # noqa: BLE001 - one bad callback must not stop the node
                if self._stop.is_set() or not self.context.ok():
                    break
                self.errors += 1
                self.node.get_logger().error(f"callback failed: {type(exc).__name__}: {exc}")

    def log(self, text: str, level: str = "info") -> None:
        """Log ``text`` at ``level`` (debug, info, warn, error, fatal).

        rclpy keys each logging call site to one severity and raises ValueError when one site logs at
        two, so every level has its own call below."""
        logger = self.node.get_logger()
        if level == "debug":
            logger.debug(text)
        elif level == "info":
            logger.info(text)
        elif level in ("warn", "warning"):
            logger.warning(text)
        elif level == "error":
            logger.error(text)
        elif level == "fatal":
            logger.fatal(text)
        else:
            raise ValueError(f"unknown log level {level!r} (debug, info, warn, error, fatal)")

    def own_publisher_gids(self, topics: list[str]) -> list[str]:
        """The GIDs (hex) of this node's publishers on ``topics``, from the ROS graph."""
        name, ns = self.node.get_name(), self.node.get_namespace()
        return sorted(gid_hex(info.endpoint_gid) for topic in topics
                      for info in self.node.get_publishers_info_by_topic(topic)
                      if info.node_name == name and info.node_namespace == ns)

    def close(self) -> None:
        self._stop.set()
        if self._thread is not None:
            self._thread.join(timeout=2.0)
            self._thread = None
        try:
            self.executor.shutdown(timeout_sec=0.5)
            self.node.destroy_node()
        finally:
            self.context.try_shutdown()

    def __enter__(self) -> RosNode:
        return self

    def __exit__(self, *exc) -> None:
        self.close()
