"""The A1 carrot planner against hand-computed cases: straight line, turn in place, overshoot, stuck, limits."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from live_bt_a1.carrot_planner import HARDWARE_CEILINGS, CarrotParams, CarrotPlanner, Command

from live_bt.geometry import Pose2D, wrap_angle
from live_bt.robot import RobotModel

DT = 0.05


def integrate(pose: Pose2D, cmd: Command, dt: float = DT) -> Pose2D:
    """Body-frame velocities applied for dt (exact enough at 20 Hz)."""
    c, s = math.cos(pose.yaw), math.sin(pose.yaw)
    return Pose2D(pose.x + (c * cmd.vx - s * cmd.vy) * dt, pose.y + (s * cmd.vx + c * cmd.vy) * dt,
                  wrap_angle(pose.yaw + cmd.wz * dt))


def drive(planner: CarrotPlanner, pose: Pose2D, seconds: float, t0: float = 0.0):
    """Run the closed loop; returns the poses and commands."""
    poses, cmds = [pose], []
    t = t0
    for _ in range(int(round(seconds / DT))):
        cmd = planner.update(pose, t)
        cmds.append(cmd)
        if cmd.state != "running":
            break
        pose = integrate(pose, cmd)
        poses.append(pose)
        t += DT
    return poses, cmds


def test_straight_line_first_commands_are_acceleration_limited_then_reaches_goal():
    p = CarrotParams()
    planner = CarrotPlanner(p)
    planner.set_path(np.array([[0.0, 0.0], [5.0, 0.0]]), Pose2D(5.0, 0.0, 0.0))
    c0 = planner.update(Pose2D(0, 0, 0), 0.0)
    # carrot straight ahead: no sideways or turning; speed limited by max_ax * control_period
    assert c0 == Command(pytest.approx(p.max_ax * DT), 0.0, 0.0, "running")
    c1 = planner.update(Pose2D(0, 0, 0), DT)
    assert c1.vx == pytest.approx(2 * p.max_ax * DT)

    planner = CarrotPlanner(p)
    planner.set_path(np.array([[0.0, 0.0], [5.0, 0.0]]), Pose2D(5.0, 0.0, 0.0))
    poses, cmds = drive(planner, Pose2D(0, 0, 0), 30.0)
    assert cmds[-1].state == "reached" and cmds[-1].is_zero
    end = poses[-1]
    assert math.hypot(end.x - 5.0, end.y) <= p.goal_tolerance_xy
    xs = np.array([q.x for q in poses])
    assert np.all(np.diff(xs) >= -1e-12), "the robot never backs up on a straight line"
    assert xs.max() <= 5.0 + 1e-9, "decelerates in time: no overshoot"
    assert max(c.vx for c in cmds) == pytest.approx(p.max_vx)
    # 5 m at 0.6 m/s with 1 m/s^2 ramps: about 5/0.6 + 0.6 s
    assert 8.0 < len(cmds) * DT < 11.0


@pytest.mark.parametrize("carrot_dir, sign", [((-1.0, 0.0), +1), ((0.0, 1.0), +1), ((0.0, -1.0), -1)])
def test_turns_in_place_when_carrot_is_far_off_heading(carrot_dir, sign):
    p = CarrotParams()
    planner = CarrotPlanner(p)
    goal = Pose2D(3 * carrot_dir[0], 3 * carrot_dir[1], 0.0)
    planner.set_path(np.array([[0.0, 0.0], [goal.x, goal.y]]), goal)
    cmd = planner.update(Pose2D(0, 0, 0), 0.0)
    assert cmd.vx == 0.0 and cmd.vy == 0.0
    assert cmd.wz == pytest.approx(sign * p.max_aw * DT)   # full rate asked, acceleration-limited
    # after turning to face it, it drives there and arrives
    poses, cmds = drive(planner, Pose2D(0, 0, 0), 30.0, t0=DT)
    assert cmds[-1].state == "reached"
    assert poses[-1].distance_to(goal) <= p.goal_tolerance_xy
    # the first moves are pure rotation
    turning = [c for c in cmds[:10]]
    assert all(c.vx == 0.0 for c in turning) and all(math.copysign(1, c.wz) == sign for c in turning)


def test_overshoot_past_goal_turns_back_and_returns():
    p = CarrotParams()
    planner = CarrotPlanner(p)
    planner.set_path(np.array([[0.0, 0.0], [5.0, 0.0]]), Pose2D(5.0, 0.0, 0.0))
    start = Pose2D(5.6, 0.0, 0.0)  # 0.6 m past the goal, facing away from it
    cmd = planner.update(start, 0.0)
    assert cmd.vx == 0.0 and abs(cmd.wz) > 0, "carrot is behind (bearing pi): turn in place"
    poses, cmds = drive(planner, start, 30.0, t0=DT)
    assert cmds[-1].state == "reached"
    end = poses[-1]
    assert math.hypot(end.x - 5.0, end.y) <= p.goal_tolerance_xy
    assert abs(wrap_angle(end.yaw)) <= p.goal_tolerance_yaw, "final heading aligned to the goal's yaw"


def test_final_heading_alignment_in_place():
    p = CarrotParams()
    planner = CarrotPlanner(p)
    planner.set_path(np.zeros((0, 2)), Pose2D(1.0, 1.0, math.pi / 2))
    cmd = planner.update(Pose2D(1.0, 1.0, 0.0), 0.0)
    assert cmd.vx == 0.0 and cmd.vy == 0.0 and cmd.wz > 0
    poses, cmds = drive(planner, Pose2D(1.0, 1.0, 0.0), 10.0, t0=DT)
    assert cmds[-1].state == "reached"
    assert abs(wrap_angle(poses[-1].yaw - math.pi / 2)) <= p.goal_tolerance_yaw
    assert poses[-1].distance_to(Pose2D(1, 1)) < 1e-9

    off = CarrotPlanner(CarrotParams(align_final_heading=False))
    off.set_path(None, Pose2D(1.0, 1.0, math.pi / 2))
    assert off.update(Pose2D(1.0, 1.0, 0.0), 0.0).state == "reached"


def test_stuck_when_pose_does_not_progress():
    p = CarrotParams(stuck_timeout=2.0, stuck_min_progress=0.1)
    planner = CarrotPlanner(p)
    planner.set_path(np.array([[0.0, 0.0], [5.0, 0.0]]), Pose2D(5.0, 0.0, 0.0))
    blocked = Pose2D(0.0, 0.0, 0.0)
    states = []
    for k in range(60):  # 3 s against a wall
        states.append(planner.update(blocked, k * DT))
    t_stuck = next(k * DT for k, c in enumerate(states) if c.state == "stuck")
    assert 2.0 < t_stuck <= 2.0 + 2 * DT
    assert all(c.state == "running" for c in states if c is not None and states.index(c) * DT <= 2.0)
    assert states[-1].is_zero and planner.state == "stuck"
    # latched until a new path
    assert planner.update(Pose2D(1.0, 0.0, 0.0), 3.1).state == "stuck"
    planner.set_path(np.array([[0.0, 0.0], [5.0, 0.0]]), Pose2D(5.0, 0.0, 0.0))
    assert planner.update(blocked, 3.2).state == "running"


def test_flipping_between_turning_and_tracking_is_not_progress():
    p = CarrotParams(stuck_timeout=2.0)
    planner = CarrotPlanner(p)
    planner.set_path(np.array([[0.0, 0.0], [5.0, 0.0]]), Pose2D(5.0, 0.0, 0.0))
    states = [planner.update(Pose2D(0.0, 0.0, 0.0 if k % 2 else 1.2), k * DT).state for k in range(60)]
    assert states[10] == "running" and states[-1] == "stuck"


def test_long_turn_in_place_is_progress():
    p = CarrotParams(stuck_timeout=1.0, max_wz=0.5)
    planner = CarrotPlanner(p)
    planner.set_path(np.array([[0.0, 0.0], [-5.0, 0.0]]), Pose2D(-5.0, 0.0, math.pi))
    poses, cmds = drive(planner, Pose2D(0.0, 0.0, 0.0), 40.0)  # 180 deg at 0.5 rad/s takes > 6 s
    assert cmds[-1].state == "reached"


def test_slow_progress_is_not_stuck():
    p = CarrotParams(stuck_timeout=2.0, stuck_min_progress=0.1)
    planner = CarrotPlanner(p)
    planner.set_path(np.array([[0.0, 0.0], [5.0, 0.0]]), Pose2D(5.0, 0.0, 0.0))
    for k in range(200):  # creeping at 0.1 m/s: 0.1 m every second, well within the 2 s timeout
        assert planner.update(Pose2D(0.1 * k * DT, 0.0, 0.0), k * DT).state == "running"


def test_stop_zeroes_at_once_and_drops_path():
    planner = CarrotPlanner()
    planner.set_path(np.array([[0.0, 0.0], [5.0, 0.0]]), Pose2D(5.0, 0.0, 0.0))
    pose = Pose2D(0, 0, 0)
    for k in range(40):
        cmd = planner.update(pose, k * DT)
        pose = integrate(pose, cmd)
    assert cmd.vx > 0.5
    planner.stop()
    assert planner.update(pose, 40 * DT).is_zero
    assert planner.goal is None


def test_follows_corner_path_without_cutting_back():
    p = CarrotParams()
    planner = CarrotPlanner(p)
    path = np.array([[0.0, 0.0], [3.0, 0.0], [3.0, 3.0], [0.0, 3.0]])
    planner.set_path(path, Pose2D(0.0, 3.0, math.pi))
    poses, cmds = drive(planner, Pose2D(0, 0, 0), 60.0)
    assert cmds[-1].state == "reached"
    pts = np.array([[q.x, q.y] for q in poses])
    # never far from the polyline (corner cutting is bounded by the lookahead)
    d = np.min(np.stack([_dist_to_segment(pts, path[i], path[i + 1]) for i in range(3)]), axis=0)
    assert d.max() < p.lookahead


def _dist_to_segment(pts, a, b):
    ab = b - a
    t = np.clip(((pts - a) @ ab) / (ab @ ab), 0, 1)
    return np.linalg.norm(pts - (a + t[:, None] * ab), axis=1)


@pytest.mark.parametrize("key", sorted(HARDWARE_CEILINGS))
def test_values_above_hardware_ceiling_are_refused(key):
    with pytest.raises(ValueError, match=key):
        CarrotParams(**{key: HARDWARE_CEILINGS[key] * 1.01})
    CarrotParams(**{key: HARDWARE_CEILINGS[key]})  # the ceiling itself is allowed


@pytest.mark.parametrize("bad", [{"lookahead": 0.0}, {"max_vx": -1.0}, {"max_wz": float("nan")},
                                 {"goal_tolerance_xy": "big"}, {"stuck_timeout": float("inf")},
                                 {"align_final_heading": 1}, {"turn_in_place_angle": 4.0}])
def test_bad_values_are_refused_naming_the_key(bad):
    (key,) = bad
    with pytest.raises(ValueError, match=key):
        CarrotParams(**bad)


def test_from_dict_and_from_model():
    with pytest.raises(ValueError, match="max_speed"):
        CarrotParams.from_dict({"max_speed": 3})
    m = RobotModel(kind="a1", max_linear_speed=0.5, max_angular_speed=1.5)
    p = CarrotParams.from_model(m, lookahead=0.8)
    assert (p.max_vx, p.max_wz, p.lookahead) == (0.5, 1.5, 0.8)
    with pytest.raises(ValueError, match="max_vx"):
        CarrotParams.from_model(RobotModel(max_linear_speed=3.0))


def test_bad_path_shape_is_refused():
    with pytest.raises(ValueError, match="K, 2"):
        CarrotPlanner().set_path(np.zeros((3, 3)), Pose2D(0, 0))


@settings(max_examples=60, deadline=None)
@given(st.lists(st.tuples(st.floats(-20, 20), st.floats(-20, 20)), min_size=1, max_size=6),
       st.floats(-20, 20), st.floats(-20, 20), st.floats(-math.pi, math.pi),
       st.lists(st.tuples(st.floats(-3, 3), st.floats(-3, 3), st.floats(-4, 4), st.floats(0.0, 0.5)),
                min_size=1, max_size=25))
def test_every_command_within_speed_and_acceleration_limits(path, x, y, yaw, jumps):
    """Even with poses that teleport (hostile odometry), each command respects every limit."""
    p = CarrotParams(max_vx=HARDWARE_CEILINGS["max_vx"], max_vy=HARDWARE_CEILINGS["max_vy"],
                     max_wz=HARDWARE_CEILINGS["max_wz"], heading_gain=50.0)
    planner = CarrotPlanner(p)
    planner.set_path(np.array(path), Pose2D(path[-1][0], path[-1][1], 0.3))
    pose, t, last = Pose2D(x, y, yaw), 0.0, Command(0.0, 0.0, 0.0)
    for i, (jx, jy, jyaw, dt) in enumerate(jumps):
        t += dt
        cmd = planner.update(pose, t)
        if i == 0:
            dt = p.control_period  # the first update assumes one control period since standstill
        assert abs(cmd.vx) <= p.max_vx + 1e-12 and abs(cmd.vy) <= p.max_vy + 1e-12
        assert abs(cmd.wz) <= p.max_wz + 1e-12
        if not cmd.is_zero:  # a zero command is a stop, always allowed at once
            step = min(dt, 10 * p.control_period) if dt > 0 else 0.0
            assert abs(cmd.vx - last.vx) <= p.max_ax * step + 1e-9
            assert abs(cmd.vy - last.vy) <= p.max_ay * step + 1e-9
            assert abs(cmd.wz - last.wz) <= p.max_aw * step + 1e-9
        last = cmd
        pose = Pose2D(pose.x + jx, pose.y + jy, wrap_angle(pose.yaw + jyaw))
