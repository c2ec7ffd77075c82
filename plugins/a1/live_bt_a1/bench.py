"""Speed of the A1 stack: carrot planner update time, and the CAN plugin's real-time factor on a SimClock.

Run: ``.venv/bin/python -m live_bt_a1.bench``; prints medians of several repeats, last line ``name: value unit``.
"""

from __future__ import annotations

import math
import statistics
import time
import uuid

import numpy as np

from live_bt.clock import SimClock
from live_bt.geometry import Pose2D
from live_bt.robot import NavStatus, PluginContext, RobotModel

from .carrot_planner import CarrotPlanner
from .plugin import A1Plugin


def planner_update_us(repeats: int = 5, n: int = 20000) -> float:
    """Median microseconds per update while following a 40-vertex path in closed loop."""
    t = np.linspace(0, 4 * math.pi, 40)
    path = np.column_stack([t, np.sin(t)])
    out = []
    for _ in range(repeats):
        pl = CarrotPlanner()
        pl.set_path(path, Pose2D(path[-1, 0], path[-1, 1]))
        pose, now = Pose2D(0.0, 0.0, 0.0), 0.0
        t0 = time.perf_counter()
        for _ in range(n):
            cmd = pl.update(pose, now)
            c, s = math.cos(pose.yaw), math.sin(pose.yaw)
            pose = Pose2D(pose.x + (c * cmd.vx - s * cmd.vy) * 0.05, pose.y + (s * cmd.vx + c * cmd.vy) * 0.05,
                          pose.yaw + cmd.wz * 0.05)
            now += 0.05
            if cmd.state != "running":
                pl.set_path(path, Pose2D(path[-1, 0], path[-1, 1]))
                pose = Pose2D(0.0, 0.0, 0.0)
        out.append((time.perf_counter() - t0) / n * 1e6)
    return statistics.median(out)


def can_realtime_factor(repeats: int = 3, dt: float = 0.01) -> float:
    """Median sim seconds per wall second: plugin (20 Hz) + emulator on the virtual bus, driving 6 m goals."""
    out = []
    for _ in range(repeats):
        clock = SimClock()
        model = RobotModel(kind="a1", footprint_radius=0.3, max_linear_speed=0.6, max_angular_speed=1.0)
        robot = A1Plugin.create("a1", model, {"can": {"channel": f"bench-{uuid.uuid4().hex[:6]}"}, "emulator": True},
                       PluginContext(clock=clock))
        t0 = time.perf_counter()
        for goal in (Pose2D(6, 0, math.pi), Pose2D(0, 0, 0)):
            h = robot.navigate(goal)
            while h.status is NavStatus.RUNNING and clock.now() < 120:
                clock.advance(dt)
        out.append(clock.now() / (time.perf_counter() - t0))
        robot.close()
    return statistics.median(out)


def main() -> None:
    us = planner_update_us()
    print(f"carrot planner update: {us:.1f} us (median of 5 x 20000)")
    rtf = can_realtime_factor()
    print(f"a1 CAN plugin + emulator, SimClock dt 0.01 s, control 20 Hz, odometry 50 Hz: {rtf:.0f} x real time")
    print(f"a1_carrot_update: {us:.1f} us")


if __name__ == "__main__":
    main()
