"""Small hand-made worlds (a room, a corridor with a doorway) and a runner that drives a robot to a goal.

For tests and benchmarks of any robot plugin: the worlds are plain live_bt.world.model.World objects.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from live_bt.clock import SimClock
from live_bt.geometry import Pose2D
from live_bt.maps.vectormap import VectorMap
from live_bt.robot import NavigationHandle, RobotPlugin
from live_bt.world.model import Obstacle, Person, TargetLocation, World, box_polygon


def rect(x0: float, y0: float, x1: float, y1: float) -> list[list[float]]:
    """The four wall segments of the axis-aligned rectangle [x0, x1] x [y0, y1]."""
    return [[x0, y0, x1, y0], [x1, y0, x1, y1], [x1, y1, x0, y1], [x0, y1, x0, y0]]


def room_world(size=(10.0, 8.0), walls=(), targets=None, clutter=(), people=(), starts=None) -> World:
    """A rectangular room (plus extra wall segments) with optional targets, clutter boxes and people."""
    segs = rect(0.0, 0.0, *size) + [list(w) for w in walls]
    targets = targets or {}
    return World(name="test room", map=VectorMap(np.array(segs, dtype=float), "room"), map_path=Path("room"),
                 target_size=(0.55, 0.35),
                 targets={n: TargetLocation(n, x, y, yaw, "easy") for n, (x, y, yaw) in targets.items()},
                 clutter=[Obstacle(n, box_polygon(x, y, 0.0, 0.5, 0.5)) for n, (x, y) in clutter],
                 people=[Person(n, route, speed, 0.25) for n, route, speed in people],
                 initial_conditions=[starts] if starts else [], target_sets=[list(targets)] if targets else [])


def corridor_world(**kw) -> World:
    """A 12 m x 6 m room split by a wall with a 1.0 m doorway at x 5.5-6.5."""
    walls = [(0.0, 3.0, 5.5, 3.0), (6.5, 3.0, 12.0, 3.0)]
    return room_world(size=(12.0, 6.0), walls=walls, **kw)


def drive(robot: RobotPlugin, clock: SimClock, goal: Pose2D, limit: float = 120.0,
          tick: float = 0.2) -> NavigationHandle:
    """Navigate to ``goal`` and advance the clock until the handle is done (or ``limit`` s pass)."""
    h = robot.navigate(goal)
    t_end = clock.now() + limit
    while not h.status.done and clock.now() < t_end:
        clock.advance(tick)
    return h
