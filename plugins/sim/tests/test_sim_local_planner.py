"""The sim's local planner: sweep, steer, brake on live returns, and memory of the lidar's blind cone."""

from __future__ import annotations

import math

import numpy as np
from live_bt_sim.config import SafetyParams
from live_bt_sim.local_planner import LocalPlanner

from live_bt.geometry import Pose2D
from live_bt.scan import LaserScan


def scan_with(points_body: list[tuple[float, float]], stamp: float = 0.0) -> LaserScan:
    """A 270 deg, 1081-beam scan seeing nothing but the given body-frame points."""
    n = 1081
    a0, inc = -math.radians(135), math.radians(270) / (n - 1)
    ranges = np.full(n, np.inf, dtype=np.float32)
    for x, y in points_body:
        i = int(round((math.atan2(y, x) - a0) / inc))
        if 0 <= i < n:
            ranges[i] = math.hypot(x, y)
    return LaserScan(ranges=ranges, angle_min=a0, angle_increment=inc, range_min=0.05, range_max=20.0,
                     stamp=stamp)


def planner() -> LocalPlanner:
    return LocalPlanner(SafetyParams(), radius=0.25, max_vx=0.3, max_vy=0.3)


def test_brakes_for_a_point_ahead_and_not_for_one_beside_the_sweep():
    lp = planner()
    wall = [(0.4, y) for y in np.arange(-1.5, 1.5, 0.01)]     # a wall 0.4 m ahead, across the way
    lp.set_scan(scan_with(wall), Pose2D(0, 0, 0))
    vx, vy = lp.command(Pose2D(0, 0, 0), 0.3, 0.0)
    assert vx < 0.12                                          # 0.13 m of sweep left: it closes in slowly
    lp.set_scan(scan_with([(0.27, y) for y in np.arange(-1.5, 1.5, 0.01)]), Pose2D(0, 0, 0))
    assert lp.command(Pose2D(0, 0, 0), 0.3, 0.0)[0] <= 0.0 and lp.blocked_ahead
    lp.set_scan(scan_with([(0.4, 1.0)]), Pose2D(0, 0, 0))
    assert lp.command(Pose2D(0, 0, 0), 0.3, 0.0) == (0.3, 0.0)


def test_steers_off_a_wall_it_would_brush():
    lp = planner()
    wall = [(x, 0.3) for x in np.arange(-0.2, 2.0, 0.02)]     # 0.3 m to the left: inside footprint + margin
    lp.set_scan(scan_with(wall), Pose2D(0, 0, 0))
    vx, vy = lp.command(Pose2D(0, 0, 0), 0.3, 0.0)
    assert vx > 0.0 and vy < 0.0                              # forward, turned away from the wall


def test_remembers_what_it_saw_once_it_is_behind():
    lp = planner()
    lp.set_scan(scan_with([(0.4, y) for y in np.arange(-1.5, 1.5, 0.01)], 0.0), Pose2D(0, 0, 0))
    # the robot turned around: the obstacle is now straight behind, in the 90 deg blind cone
    lp.set_scan(scan_with([], 0.1), Pose2D(0, 0, math.pi))
    vx, vy = lp.command(Pose2D(0, 0, math.pi), -0.3, 0.0)    # backing toward it
    assert -vx < 0.12                                         # braked for what it no longer sees
    # once the scan looks that way again and sees nothing, the memory is cleared
    lp.set_scan(scan_with([], 0.2), Pose2D(0, 0, 0))
    assert lp.command(Pose2D(0, 0, 0), 0.3, 0.0) == (0.3, 0.0)
