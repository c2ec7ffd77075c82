"""Networked search server over DDS: latency of a robot's pose reaching the server, and server-side cost of
validating + applying one FoV message. Medians.

DDS stays on loopback: outside scripts/private_net.sh this script re-runs itself inside it.
Run: .venv/bin/python benchmarks/ros_transport.py
"""

from __future__ import annotations

import copy
import os
import statistics
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def main() -> int:
    if os.environ.get("LIVE_BT_PRIVATE_NET") != "1":
        if os.environ.get("LIVE_BT_NO_PRIVATE_NET") == "1":
            print("ros_pose_to_server_latency_median: nan ms (no private network namespace; not measured)")
            return 0
        return subprocess.call([str(ROOT / "scripts" / "private_net.sh"), sys.executable, __file__])

    from live_bt.clock import SimClock
    from live_bt.executive.assembly import build_server, choose_run, local_search_map
    from live_bt.fov import camera_triangle, lidar_rectangle
    from live_bt.geometry import Pose2D
    from live_bt.robot import PoseEstimate
    from live_bt.ros2.convert import fov_markers
    from live_bt.ros2.remote_server import RemoteServer
    from live_bt.ros2.ros_node import RosNode
    from live_bt.ros2.server_node import ServerNode

    choice = choose_run("live_short", initial_condition=1, targets=0)
    server = build_server(choice, SimClock())
    server.initial_plans()
    sros, rros = RosNode("bench_server"), RosNode("bench_robot")
    node = ServerNode(server, sros)
    grid, sm = local_search_map(choice)
    remote = RemoteServer(rros, "hsr", list(server.robots), grid, copy.deepcopy(sm), server.clock,
                          server.config.setting)
    sros.start()
    rros.start()
    try:
        end = time.monotonic() + 15
        while remote._pose_pub.get_subscription_count() == 0 and time.monotonic() < end:
            time.sleep(0.01)
        start = server.robots["hsr"].spec.start
        latencies = []
        for i in range(200):
            pose = Pose2D(start.x + 0.001 * (i + 1), start.y, start.yaw)
            t0 = time.perf_counter()
            remote.observe("hsr", PoseEstimate(pose, 0.0), [], [], [])
            while server.robots["hsr"].pose.x != pose.x and time.perf_counter() - t0 < 1.0:
                time.sleep(0.0002)
            latencies.append((time.perf_counter() - t0) * 1e3)
            time.sleep(0.005)      # about the rate of a team's localization steps, not a flood
        fov_cost = []
        for i in range(100):
            pose = Pose2D(start.x + 0.01 * i, start.y, start.yaw + 0.05 * i)
            msg = fov_markers([lidar_rectangle(pose, 4.0, 4.0), camera_triangle(pose, 1.0, 4.0)], 0.0)
            t0 = time.perf_counter()
            node._guard("hsr", "fov", node._on_fov, msg)
            fov_cost.append((time.perf_counter() - t0) * 1e3)
        print(f"pose round trips: {len(latencies)}; lost: {sum(v >= 1000 for v in latencies)}")
        print(f"fov_message_validate_and_apply_median: {statistics.median(fov_cost):.2f} ms")
        print(f"ros_pose_to_server_latency_median: {statistics.median(latencies):.2f} ms")
    finally:
        rros.close()
        sros.close()
    return 0


if __name__ == "__main__":
    sys.exit(main())
