"""Each failure mode provoked on purpose, and the navigation that keeps drift from causing them: the local
planner sees what the lidar sees (HSR passes a door despite drift, stops short of a wall beyond its goal,
drives around an unmapped object), a robot that cannot see bumps (HSR e-stop, A1 contact without e-stop),
A1 fall from its per-metre hazard, comms loss from an injected freeze."""

from __future__ import annotations

import math

import numpy as np
import pytest
from live_bt_sim.failures import FallHazard
from live_bt_sim.models import default_model
from live_bt_sim.testing import make, quiet

from live_bt.geometry import Pose2D
from live_bt.robot import FailureReason, NavStatus
from live_bt.testing.worlds import corridor_world, drive

DOOR_GOAL = Pose2D(6.0, 5.0, math.pi / 2)   # straight up through the doorway at x 5.5-6.5


def blind(kind: str):
    """A default model whose lidar sees nothing beyond 6 cm: the robot drives on its estimate alone."""
    m = default_model(kind)
    m.lidar.range_max = 0.06
    m.lidar.range_min = 0.05
    return m


def robot_at_door(error_x: float, kind: str = "hsr", model=None, **params):
    robots, sim, clock = make(corridor_world(), {"r": quiet(kind=kind, start=[6.0, 1.2, math.pi / 2],
                                                            model=model, **params)})
    r = robots["r"]
    r.drift.ex = error_x     # the estimate sits error_x to the right of the truth
    r._sense(sim.t)
    return r, sim, clock


def test_hsr_with_drift_passes_the_door_it_sees():
    r, sim, clock = robot_at_door(0.38)
    h = drive(r, clock, DOOR_GOAL, limit=60.0)
    assert h.status is NavStatus.SUCCEEDED and r.healthy()
    assert not sim.truth.events_of("r", "contact")
    tr = sim.truth.trajectory("r")
    clear = [sim.contacts.clearance(x, y)[0] for x, y in tr[:, 1:3]]
    assert min(clear) > r.radius + 0.01       # it kept off the jamb it would have swiped


def test_blind_hsr_bumps_when_drift_moves_its_true_footprint_into_a_door_jamb():
    r, sim, clock = robot_at_door(0.38, model=blind("hsr"))
    h = drive(r, clock, DOOR_GOAL, limit=60.0)
    assert h.status is NavStatus.FAILED and h.reason is FailureReason.BUMPED
    assert not r.healthy() and r.failure() is FailureReason.BUMPED
    ev = sim.truth.events_of("r", "bumped")
    assert len(ev) == 1 and ev[0].detail == "map"
    assert ev[0].x == pytest.approx(6.0 - 0.35, abs=0.08)   # ~0.35 m left of the doorway's centre line
    x, y = r.true_pose.x, r.true_pose.y                     # e-stopped for good
    h2 = r.navigate(Pose2D(2.0, 1.0, 0.0))
    assert h2.status is NavStatus.FAILED and h2.reason is FailureReason.BUMPED
    clock.advance(5.0)
    assert (r.true_pose.x, r.true_pose.y) == (x, y)


def test_same_trip_without_drift_passes_the_door():
    r, sim, clock = robot_at_door(0.0)
    h = drive(r, clock, DOOR_GOAL, limit=60.0)
    assert h.status is NavStatus.SUCCEEDED and r.healthy()
    assert not sim.truth.events


@pytest.mark.parametrize("kind", ["hsr", "a1"])
def test_goal_beyond_which_a_wall_stands_is_reached_short_of_the_wall(kind):
    # the estimate is 0.3 m behind the truth along the lane: the goal, 0.45 m from the wall ahead on the map,
    # lies 0.15 m from it for the true robot; the live scan shows the wall and the robot stops short
    robots, sim, clock = make(corridor_world(), {"r": quiet(kind=kind, start=[1.0, 1.5, 0.0])})
    r = robots["r"]
    r.drift.ex = -0.3
    r._sense(sim.t)
    h = drive(r, clock, Pose2D(11.55, 1.5, 0.0), limit=90.0)
    assert h.status is NavStatus.SUCCEEDED and r.healthy()
    assert not sim.truth.events_of("r", "contact")
    assert 12.0 - r.true_pose.x > r.radius


@pytest.mark.parametrize("kind", ["hsr", "a1"])
def test_unmapped_box_in_the_lane_is_driven_around(kind):
    from live_bt.world.model import Obstacle

    world = corridor_world()
    world.clutter.append(Obstacle("box", np.array([[5.75, 1.25], [6.25, 1.25], [6.25, 1.75], [5.75, 1.75]])))
    robots, sim, clock = make(world, {"r": quiet(kind=kind, start=[1.0, 1.5, 0.0])})
    r = robots["r"]
    h = drive(r, clock, Pose2D(11.0, 1.5, 0.0), limit=120.0)
    assert h.status is NavStatus.SUCCEEDED and r.healthy()
    assert not sim.truth.events_of("r", "contact")


def test_blind_a1_pushes_against_the_jamb_without_e_stop():
    r, sim, clock = robot_at_door(0.32, kind="a1", model=blind("a1"), safety={"give_up_after": 10.0})
    h = drive(r, clock, DOOR_GOAL, limit=40.0)
    assert r.healthy() and h.reason is not FailureReason.BUMPED
    assert sim.truth.events_of("r", "contact")
    tr = sim.truth.trajectory("r")
    clear = [sim.contacts.clearance(x, y)[0] for x, y in tr[:, 1:3]]
    assert min(clear) > r.radius - 0.07      # never inside the wall


def test_a1_falls_with_its_per_metre_hazard():
    robots, sim, clock = make(corridor_world(), {"a1": quiet(kind="a1", start=[1.0, 1.0, 0.0],
                                                             fall_hazard_per_m=3.0)}, seed=2)
    r = robots["a1"]
    h = drive(r, clock, Pose2D(10.0, 1.0, 0.0), limit=60.0)
    assert h.status is NavStatus.FAILED and h.reason is FailureReason.FELL
    assert r.failure() is FailureReason.FELL and not r.healthy()
    assert sim.truth.events_of("a1", "fell")
    assert sim.truth.distance("a1") < 3.0
    # the HSR default never falls
    robots, sim, clock = make(corridor_world(), {"hsr": quiet(start=[1.0, 1.0, 0.0])})
    assert drive(robots["hsr"], clock, Pose2D(10.0, 1.0, 0.0), limit=60.0).status is NavStatus.SUCCEEDED


def test_fall_hazard_is_per_metre():
    hazard = FallHazard(0.1, np.random.default_rng(0))
    walked = []
    for _ in range(400):
        d = 0.0
        while not hazard.falls(0.05):
            d += 0.05
        walked.append(d)
    assert np.mean(walked) == pytest.approx(10.0, rel=0.15)   # exponential with mean 1 / lambda
    assert not FallHazard(0.0, np.random.default_rng(0)).falls(100.0)


def test_freeze_stops_pose_and_scan_then_the_goal_fails_as_comms_lost():
    robots, sim, clock = make(corridor_world(), {"hsr": quiet(start=[1.0, 1.0, 0.0], freeze_at=2.0,
                                                              comms_timeout=1.5)})
    r = robots["hsr"]
    h = r.navigate(Pose2D(10.0, 1.0, 0.0))
    clock.advance(1.9)
    assert r.pose().stamp == pytest.approx(1.9)
    clock.advance(0.2)
    frozen_pose, frozen_scan = r.pose(), r.scan()
    assert frozen_pose.stamp < 2.0 + 1e-9
    clock.advance(1.0)                      # t = 3.1: silent, not yet declared lost
    assert r.pose() is frozen_pose and r.scan() is frozen_scan
    assert h.status is NavStatus.RUNNING and r.healthy()
    x = r.true_pose.x
    clock.advance(0.6)                      # t = 3.7 > 2.0 + 1.5
    assert h.status is NavStatus.FAILED and h.reason is FailureReason.COMMS_LOST
    assert not r.healthy() and r.failure() is FailureReason.COMMS_LOST
    assert r.true_pose.x == pytest.approx(x, abs=0.1)   # the base stopped when it lost its link
    assert [e.kind for e in sim.truth.events_of("hsr")] == ["frozen", "comms_lost"]
    assert r.navigate(Pose2D(2.0, 2.0, 0.0)).reason is FailureReason.COMMS_LOST
