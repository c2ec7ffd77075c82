"""The A1 plugin over CAN, end to end on python-can's virtual bus (loopback, in-process) against the emulator."""

from __future__ import annotations

import math
import uuid

import can
import numpy as np
import pytest
from live_bt_a1.can_adapter import CanBaseAdapter, CanConfig
from live_bt_a1.can_codec import (
    DBC_PATH,
    FAULT_LOW_BATTERY,
    FAULT_MOTOR_OVERTEMP,
    FAULT_WATCHDOG,
    FrameCodec,
)
from live_bt_a1.carrot_planner import HARDWARE_CEILINGS
from live_bt_a1.emulator import A1BaseEmulator

from live_bt.clock import SimClock
from live_bt.errors import ParameterError
from live_bt.geometry import Pose2D
from live_bt.maps.occupancy import OccupancyGrid
from live_bt.plugins import load_plugin
from live_bt.robot import FailureReason, NavStatus, PluginContext, RobotModel

DT = 0.01
A1_MODEL = RobotModel(kind="a1", footprint_radius=0.3, max_linear_speed=0.6, max_angular_speed=1.0)


def channel() -> str:
    return f"a1-test-{uuid.uuid4().hex[:8]}"


class Rig:
    """A SimClock, the A1 plugin (built through its entry point) and its emulated base on a private channel."""

    def __init__(self, params=None, world=None, start=(1.0, 2.0, 0.0)):
        self.clock = SimClock()
        self.channel = channel()
        params = {"start": list(start), "can": {"interface": "virtual", "channel": self.channel},
                  "emulator": True, **(params or {})}
        self.robot = load_plugin("a1").create("a1", A1_MODEL, params, PluginContext(clock=self.clock, world=world))
        self.emu = self.robot.emulator
        self.start = Pose2D(*start)
        self.trace: list[tuple[float, float]] = []
        self.clock.on_advance(lambda t, dt: self.trace.append(self.true_xy()))

    def true_xy(self) -> tuple[float, float]:
        p = self.start.compose(Pose2D(self.emu.x, self.emu.y, self.emu.yaw))
        return (p.x, p.y)

    def run(self, seconds: float, until=None) -> None:
        for _ in range(int(round(seconds / DT))):
            self.clock.advance(DT)
            if until is not None and until():
                return

    def drive(self, goal: Pose2D, seconds: float = 60.0):
        h = self.robot.navigate(goal)
        self.run(seconds, until=lambda: h.status.done)
        return h

    def close(self):
        self.robot.close()


@pytest.fixture
def rig():
    rigs = []

    def make(**kw):
        rigs.append(Rig(**kw))
        return rigs[-1]

    yield make
    for r in rigs:
        r.close()


def test_dbc_command_ranges_equal_the_hardware_ceilings_and_round_trip():
    codec = FrameCodec(DBC_PATH)
    sigs = {s.name: s for s in codec.message("A1_VelocityCmd").signals}
    for axis, key in (("vx", "max_vx"), ("vy", "max_vy"), ("wz", "max_wz")):
        assert sigs[axis].maximum == HARDWARE_CEILINGS[key] == -sigs[axis].minimum
    msg = codec.encode("A1_OdomPose", {"x": -12.345, "y": 7.5, "yaw": -3.0})
    name, v = codec.decode(msg)
    assert name == "A1_OdomPose" and v == pytest.approx({"x": -12.345, "y": 7.5, "yaw": -3.0}, abs=1e-3)
    with pytest.raises(Exception):  # noqa: B017  cantools refuses to encode out-of-range values
        codec.encode("A1_VelocityCmd", {"vx": 2.0, "vy": 0, "wz": 0, "counter": 0, "estop": 0})


def test_drives_to_goal_over_the_virtual_bus(rig):
    r = rig()
    goal = Pose2D(4.0, 4.0, math.pi / 2)
    h = r.drive(goal)
    assert h.status is NavStatus.SUCCEEDED and h.reason is None
    est = r.robot.pose()
    assert est.frame_id == "map" and est.pose.distance_to(goal) <= 0.15
    assert abs(math.remainder(est.pose.yaw - goal.yaw, 2 * math.pi)) <= 0.15
    # the base really moved there (its true pose, through the configured start pose)
    assert math.dist(r.true_xy(), (goal.x, goal.y)) <= 0.16
    c = r.robot.counters()
    assert c["malformed"] == 0 and c["rx_A1_OdomPose"] > 100 and c["rx_A1_BaseHeartbeat"] > 20
    assert r.emu.commands_received > 50
    # never faster than the model's limit
    v = np.diff(np.array(r.trace), axis=0) / DT
    assert np.linalg.norm(v, axis=1).max() <= math.hypot(0.6, 0.3) + 1e-6
    assert r.robot.path_length == pytest.approx(math.dist((1, 2), (4, 4)), rel=0.15)


class WallWorld:
    """A 6 m x 6 m room with a wall across the middle (x = 3 m) from y = 0 to 4.5 m."""

    def static_grid(self, resolution):
        n = int(round(6.0 / resolution))
        data = np.zeros((n, n), dtype=np.int8)
        data[0, :] = data[-1, :] = data[:, 0] = data[:, -1] = 100
        c = int(round(3.0 / resolution))
        data[: int(round(4.5 / resolution)), c] = 100
        return OccupancyGrid(data, resolution, Pose2D(0.0, 0.0, 0.0))


def test_plans_around_a_wall_with_the_worlds_static_grid(rig):
    r = rig(world=WallWorld(), start=(1.5, 1.0, 0.0))
    h = r.drive(Pose2D(4.5, 1.0, 0.0), seconds=90.0)
    assert h.status is NavStatus.SUCCEEDED
    assert h.path is not None and h.path[:, 1].max() > 4.5, "the plan goes round the wall's end"
    tr = np.array(r.trace)
    crossing = tr[np.abs(tr[:, 0] - 3.0) < 0.05]
    assert len(crossing) and crossing[:, 1].min() > 4.5, "the base crossed x = 3 only past the wall"


def test_goal_inside_a_wall_is_unreachable(rig):
    r = rig(world=WallWorld(), start=(1.5, 1.0, 0.0))
    h = r.drive(Pose2D(3.0, 8.0, 0.0), seconds=1.0)
    assert h.status is NavStatus.FAILED and h.reason is FailureReason.UNREACHABLE


def test_malformed_frames_are_counted_and_ignored(rig):
    r = rig()
    h = r.robot.navigate(Pose2D(4.0, 2.0, 0.0))
    r.run(1.0)
    noise = can.Bus(interface="virtual", channel=r.channel)
    bad = [
        can.Message(arbitration_id=0x555, data=b"\x01\x02", is_extended_id=False),          # unknown id
        can.Message(arbitration_id=0x200, data=b"\x01\x02\x03", is_extended_id=False),      # pose, 3 bytes
        can.Message(arbitration_id=0x300, data=b"\x01", is_extended_id=False),              # status, 1 byte
        can.Message(arbitration_id=0x300, data=bytes([7, 0, 0, 50]), is_extended_id=False),  # mode 7: no such
        can.Message(arbitration_id=0x300, data=bytes([1, 0, 0, 200]), is_extended_id=False),  # battery 200 %
        can.Message(arbitration_id=0x200, data=b"\x00" * 6 + (32767).to_bytes(2, "little"),
                    is_extended_id=False),                                                  # yaw 3.28 rad > pi
        can.Message(arbitration_id=0x200, is_extended_id=True, data=b"\x00" * 8),           # extended id
        can.Message(arbitration_id=0x200, is_remote_frame=True, dlc=8, is_extended_id=False),  # remote frame
    ]
    for _ in range(5):
        for m in bad:
            noise.send(m)
        r.run(0.1)
    # and a fuzz burst of random frames on the known ids
    rng = np.random.default_rng(7)
    n_fuzz = 0
    for _ in range(200):
        fid = int(rng.choice([0x011, 0x200, 0x201, 0x300]))
        length = int(rng.integers(0, 9))
        if fid in (0x200, 0x201) and length == 8:
            continue  # a well-formed odometry frame would be valid data, not noise
        noise.send(can.Message(arbitration_id=fid, data=rng.integers(0, 256, length, dtype=np.uint8).tobytes(),
                               is_extended_id=False))
        n_fuzz += 1
    r.run(30.0, until=lambda: h.status.done)
    noise.shutdown()
    c = r.robot.counters()
    assert c["malformed_unknown_id"] >= 5 + 5   # 0x555 and the extended-id frames
    assert c["malformed_wrong_length"] >= 10
    assert c["malformed_out_of_range"] >= 15
    assert c["malformed_bad_frame"] >= 5        # remote frames
    assert c["malformed"] >= 40 + n_fuzz // 3
    assert r.robot.healthy(), "a garbage status frame is not a fall"
    assert h.status is NavStatus.SUCCEEDED
    assert r.robot.pose().pose.distance_to(Pose2D(4.0, 2.0)) <= 0.15


def test_lost_base_heartbeat_stops_robot_then_fails_comms_lost(rig):
    r = rig(params={"comms_lost_timeout": 1.0})
    h = r.robot.navigate(Pose2D(8.0, 2.0, 0.0))
    r.run(3.0)
    assert r.robot.last_command[0] > 0.5
    r.emu.silent_heartbeat = True
    r.run(0.5 + 0.1)  # heartbeat_timeout 0.5 s and one control period
    assert r.robot.last_command == (0.0, 0.0, 0.0)
    assert h.status is NavStatus.RUNNING
    x_stopped = r.true_xy()[0]
    r.run(0.3)
    assert r.true_xy()[0] == pytest.approx(x_stopped, abs=1e-9), "the base executes the zero command"
    r.run(1.0)
    assert h.status is NavStatus.FAILED and h.reason is FailureReason.COMMS_LOST
    # back online: a new goal drives again
    r.emu.silent_heartbeat = False
    h2 = r.drive(Pose2D(x_stopped + 1.0, 2.0, 0.0), seconds=20.0)
    assert h2.status is NavStatus.SUCCEEDED


def test_lost_host_heartbeat_makes_the_base_stop(rig):
    r = rig()
    r.robot.navigate(Pose2D(8.0, 2.0, 0.0))
    r.run(3.0)
    assert r.emu.vx > 0.5
    r.robot.driver.close()       # the host freezes: no more heartbeats or commands
    r.run(0.6)                   # watchdog 0.5 s
    assert (r.emu.vx, r.emu.vy, r.emu.wz) == (0.0, 0.0, 0.0)
    assert r.emu.faults & FAULT_WATCHDOG
    x = r.emu.x
    r.run(1.0)
    assert r.emu.x == x


def test_host_heartbeat_alone_is_not_enough_for_the_base_to_move():
    ch = channel()
    emu = A1BaseEmulator("virtual", ch)
    host = CanBaseAdapter(CanConfig(channel=ch))
    try:
        t = 0.0
        for k in range(100):  # velocity commands without heartbeats: the base refuses to walk
            t = k * DT
            emu.step(t)
            host.send_velocity(0.5, 0.0, 0.0, t)
        assert emu.x == 0.0
        for k in range(100, 200):  # with heartbeats (poll sends them) it walks
            t = k * DT
            emu.step(t)
            host.poll(t)
            host.send_velocity(0.5, 0.0, 0.0, t)
        assert emu.x == pytest.approx(0.5, abs=0.05)
        assert host.odometry().x == pytest.approx(emu.x, abs=0.02) and host.link_alive(t)
    finally:
        host.close()
        emu.close()


def test_stale_odometry_stops_the_robot_and_resumes(rig):
    r = rig()
    h = r.robot.navigate(Pose2D(6.0, 2.0, 0.0))
    r.run(2.0)
    assert r.robot.last_command[0] > 0.4
    r.emu.silent_odometry = True
    r.run(0.25 + 0.06)
    assert r.robot.last_command == (0.0, 0.0, 0.0)
    assert r.robot.counters()["safety_zero_stale"] >= 1
    assert h.status is NavStatus.RUNNING
    r.emu.silent_odometry = False
    r.run(30.0, until=lambda: h.status.done)
    assert h.status is NavStatus.SUCCEEDED


def test_fall_fails_the_handle_with_fell(rig):
    r = rig()
    h = r.robot.navigate(Pose2D(6.0, 2.0, 0.0))
    r.run(2.0)
    r.emu.inject_fall()
    r.run(0.2)
    assert h.status is NavStatus.FAILED and h.reason is FailureReason.FELL
    assert not r.robot.healthy() and r.robot.failure() is FailureReason.FELL
    assert r.robot.last_command == (0.0, 0.0, 0.0)
    h2 = r.robot.navigate(Pose2D(1.0, 2.0, 0.0))
    assert h2.status is NavStatus.FAILED and h2.reason is FailureReason.FELL


def test_terminal_fault_is_fell_but_low_battery_is_not(rig):
    r = rig()
    h = r.robot.navigate(Pose2D(6.0, 2.0, 0.0))
    r.run(1.0)
    r.emu.inject_fault(FAULT_LOW_BATTERY)
    r.run(0.5)
    assert h.status is NavStatus.RUNNING and r.robot.healthy()
    r.emu.inject_fault(FAULT_MOTOR_OVERTEMP)
    r.run(0.3)
    assert h.status is NavStatus.FAILED and h.reason is FailureReason.FELL


def test_blocked_base_fails_stuck(rig):
    r = rig(params={"carrot": {"stuck_timeout": 2.0}})
    h = r.robot.navigate(Pose2D(6.0, 2.0, 0.0))
    r.run(1.0)
    r.emu.blocked = True   # walking on the spot against something
    r.run(5.0, until=lambda: h.status.done)
    assert h.status is NavStatus.FAILED and h.reason is FailureReason.STUCK


def test_stop_and_estop_send_zero_at_once(rig):
    r = rig()
    spy = can.Bus(interface="virtual", channel=r.channel)
    codec = FrameCodec()
    h = r.robot.navigate(Pose2D(8.0, 2.0, 0.0))
    r.run(3.0)
    while spy.recv(timeout=0.0) is not None:
        pass
    r.robot.stop()   # between two ticks: the zero frame is on the bus before the next control step
    frames = [codec.decode(m) for m in iter(lambda: spy.recv(timeout=0.0), None)]
    cmds = [v for name, v in filter(None, frames) if name == "A1_VelocityCmd"]
    assert cmds and (cmds[-1]["vx"], cmds[-1]["vy"], cmds[-1]["wz"]) == (0.0, 0.0, 0.0)
    assert h.status is NavStatus.CANCELLED
    r.run(0.05)
    assert r.emu.vx == 0.0
    h2 = r.robot.navigate(Pose2D(8.0, 2.0, 0.0))
    r.run(1.0)
    r.robot.estop()
    r.run(0.05)
    assert r.emu.estopped and r.emu.mode == "ESTOP" and h2.status is NavStatus.CANCELLED
    h3 = r.robot.navigate(Pose2D(8.0, 2.0, 0.0))
    r.run(1.0)
    assert h3.status is NavStatus.CANCELLED and r.emu.vx == 0.0, "e-stop is latched"
    r.robot.reset_estop()
    h4 = r.drive(Pose2D(5.0, 2.0, 0.0), seconds=20.0)
    assert h4.status is NavStatus.SUCCEEDED
    spy.shutdown()


@pytest.mark.parametrize("params, key", [
    ({"colour": "red"}, "colour"),
    ({"can": {"interface": "nonesuch", "channel": "x"}}, "interface"),
    ({"can": {"channel": "x", "speed": 3}}, "speed"),
    ({"carrot": {"max_vx": 3.0}}, "max_vx"),
    ({"carrot": {"max_wz": 9.0}}, "max_wz"),
    ({"adapter": "mavlink"}, "adapter"),
    ({"start": [0, "a"]}, "start"),
    ({"stale_timeout": 0}, "stale_timeout"),
    ({"comms_lost_timeout": 1e6}, "comms_lost_timeout"),
    ({"comms_lost_timeout": float("nan")}, "comms_lost_timeout"),
    ({"control_rate": 1e6}, "control_rate"),
    ({"control_rate": 1.0}, "control_rate"),
    ({"can": {"channel": "x", "heartbeat_timeout": 60.0}}, "heartbeat_timeout"),
])
def test_bad_plugin_config_is_refused_naming_the_key(params, key):
    with pytest.raises((ValueError, ParameterError), match=key):
        load_plugin("a1").create("a1", A1_MODEL, params, PluginContext(clock=SimClock()))


def test_model_speed_above_ceiling_is_refused():
    fast = RobotModel(kind="a1", max_linear_speed=5.0)
    with pytest.raises(ValueError, match="max_vx"):
        load_plugin("a1").create("a1", fast, {"can": {"channel": channel()}}, PluginContext(clock=SimClock()))


def test_wall_clock_runs_control_loop_and_emulator_in_threads():
    import time

    from live_bt.clock import WallClock

    clock = WallClock()
    ch = channel()
    robot = load_plugin("a1").create("a1", A1_MODEL, {"can": {"channel": ch}, "emulator": True, "start": [0, 0, 0]},
                              PluginContext(clock=clock))
    try:
        assert robot.driver.threaded
        h = robot.navigate(Pose2D(0.5, 0.0, 0.0))
        deadline = time.monotonic() + 30.0  # generous: a loaded machine only makes it slower
        while not h.status.done and time.monotonic() < deadline:
            time.sleep(0.05)
        assert h.status is NavStatus.SUCCEEDED
        assert robot.pose().pose.distance_to(Pose2D(0.5, 0.0)) <= 0.15
        assert robot.driver.errors == 0
    finally:
        robot.close()
    assert not robot.driver._thread.is_alive()


class ICWorld(WallWorld):
    initial_conditions = [{"a1": Pose2D(1.0, 1.0, 0.0)}, {"a1": Pose2D(1.5, 5.0, -math.pi / 2)}]


def test_start_pose_from_the_context_and_private_default_channels():
    clock = SimClock()
    ctx = PluginContext(clock=clock, world=ICWorld()).for_robot(ICWorld.initial_conditions[1]["a1"])
    make = load_plugin("a1").create
    a, b = make("a1", A1_MODEL, {}, ctx), make("a1", A1_MODEL, {}, ctx)
    try:
        assert a.emulator is not None, "on the virtual interface the emulated base starts by default"
        assert a.params.can["channel"] != b.params.can["channel"]
        h = a.navigate(Pose2D(1.5, 4.0, -math.pi / 2))
        for _ in range(1000):
            clock.advance(DT)
            if h.status.done:
                break
        assert h.status is NavStatus.SUCCEEDED
        # b never moved: it did not hear a's commands, and a's odometry did not reach b
        assert (b.emulator.x, b.emulator.y) == (0.0, 0.0)
        assert b.pose().pose.distance_to(Pose2D(1.5, 5.0)) < 1e-6
        assert a.emulator.y == pytest.approx(0.0, abs=0.1) and a.emulator.x == pytest.approx(1.0, abs=0.15)
    finally:
        a.close()
        b.close()


def test_no_base_on_the_bus_means_no_pose_no_motion_and_comms_lost():
    clock = SimClock()
    robot = load_plugin("a1").create("a1", A1_MODEL, {"emulator": False, "comms_lost_timeout": 1.0},
                              PluginContext(clock=clock))
    try:
        assert robot.emulator is None
        h = robot.navigate(Pose2D(3.0, 0.0, 0.0))
        for _ in range(50):
            clock.advance(DT)
        assert robot.pose() is None and robot.last_command == (0.0, 0.0, 0.0) and h.status is NavStatus.RUNNING
        for _ in range(100):
            clock.advance(DT)
        assert h.status is NavStatus.FAILED and h.reason is FailureReason.COMMS_LOST
    finally:
        robot.close()


def test_hardware_interface_needs_a_channel():
    with pytest.raises(ValueError, match="channel"):
        CanConfig.from_dict({"interface": "socketcan"})


class BoxWorld(WallWorld):
    """WallWorld's grid plus the segments a sensor sees: the 6 m x 6 m room and the wall at x = 3 m."""

    targets = {}

    def all_segments(self, target_names=()):
        return np.array([[0, 0, 6, 0], [6, 0, 6, 6], [6, 6, 0, 6], [0, 6, 0, 0], [3, 0, 3, 4.5]], dtype=float)


def test_emulated_lidar_reads_the_world_at_the_base_pose():
    from live_bt.robot import LidarModel

    model = RobotModel(kind="a1", footprint_radius=0.3, max_linear_speed=0.6,
                       lidar=LidarModel(fov=math.radians(270), beams=271, range_max=10.0, noise_std=0.0, dropout=0.0,
                                        rate=10.0))
    clock = SimClock()
    robot = load_plugin("a1").create("a1", model, {"start": [1.5, 1.0, 0.0]},
                                     PluginContext(clock=clock, world=BoxWorld()))
    try:
        assert robot.scan() is None
        clock.advance(DT)
        s1 = robot.scan()
        # beam 135 looks along +x (wall at x = 3), beam 225 along +y (wall at y = 6), beam 45 along -y (y = 0)
        assert s1.ranges[135] == pytest.approx(1.5, abs=1e-4)
        assert s1.ranges[225] == pytest.approx(5.0, abs=1e-4)
        assert s1.ranges[45] == pytest.approx(1.0, abs=1e-4)
        for _ in range(5):
            clock.advance(DT)
        assert robot.scan() is s1, "10 Hz: no new scan within 0.1 s"
        h = robot.navigate(Pose2D(2.0, 1.0, 0.0))
        for _ in range(500):
            clock.advance(DT)
            if h.status.done:
                break
        assert h.status is NavStatus.SUCCEEDED
        s2 = robot.scan()
        assert s2.stamp > s1.stamp
        assert s2.ranges[135] == pytest.approx(3.0 - robot.pose().pose.x, abs=0.01)
    finally:
        robot.close()
    with pytest.raises(ValueError, match="lidar"):
        load_plugin("a1").create("a1", model, {"lidar": "emulated", "emulator": False}, PluginContext(clock=SimClock()))
    with pytest.raises(ValueError, match="lidar"):
        load_plugin("a1").create("a1", model, {"lidar": "velodyne"}, PluginContext(clock=SimClock()))


def test_emulator_command_line_serves_a_host_on_wall_time(capsys):
    import threading

    from live_bt_a1.emulator import main

    ch = channel()
    host = CanBaseAdapter(CanConfig(channel=ch))
    done = threading.Event()
    t = threading.Thread(target=lambda: (main(["--channel", ch, "--duration", "1.0"]), done.set()), daemon=True)
    t.start()
    try:
        import time

        from live_bt.clock import WallClock

        clock = WallClock()
        while not done.is_set():
            host.poll(clock.now())
            host.send_velocity(0.3, 0.0, 0.0, clock.now())
            time.sleep(0.02)
        t.join(timeout=5)
    finally:
        host.close()
    out = capsys.readouterr().out
    assert "a1 emulator:" in out and "commands" in out
    assert host.odometry() is not None and host.odometry().x > 0.0


@pytest.mark.parametrize("params, key", [
    ({"carrot": {"max_vx": 3.0}}, "max_vx"),
    ({"can": {"interface": "socketcan"}}, "channel"),
    ({"emulator": {"odom_rate": -1}}, "odom_rate"),
    ({"adapter": "ros2", "ros2": {"cmd_vel": ""}}, "cmd_vel"),
])
def test_check_params_refuses_without_opening_anything(params, key):
    check_params = load_plugin("a1").check_params
    with pytest.raises(ValueError, match=key):
        check_params(A1_MODEL, params)
    assert check_params(A1_MODEL, {"can": {"interface": "socketcan", "channel": "can0"}}).adapter == "can"


def test_close_is_idempotent_and_stop_after_close_is_harmless(rig):
    r = rig()
    r.robot.navigate(Pose2D(3.0, 2.0, 0.0))
    r.run(1.0)
    r.robot.close()
    r.robot.close()
    r.robot.stop()
    h = r.robot.navigate(Pose2D(1.0, 2.0, 0.0))
    r.run(0.2)  # the closed plugin no longer steps
    assert h.status is NavStatus.FAILED and h.reason is FailureReason.COMMS_LOST
    assert r.robot.last_command == (0.0, 0.0, 0.0)


def test_a_frozen_heartbeat_counter_is_not_a_live_base(rig):
    r = rig()
    h = r.robot.navigate(Pose2D(8.0, 2.0, 0.0))
    r.run(2.0)
    r.emu.silent_heartbeat = True
    replay = can.Bus(interface="virtual", channel=r.channel)
    codec = FrameCodec()
    try:
        for _ in range(100):   # the same heartbeat counter over and over, as a hung base loop might send
            echo = (r.robot.adapter._hb_counter - 1) % 65536      # the host's latest: only the counter is frozen
            replay.send(codec.encode("A1_BaseHeartbeat", {"counter": 42, "echo": echo}))
            r.run(0.01)
    finally:
        replay.shutdown()
    assert r.robot.last_command == (0.0, 0.0, 0.0)
    assert r.robot.counters()["stale_heartbeats"] >= 90
    assert h.status is NavStatus.RUNNING or h.reason is FailureReason.COMMS_LOST


def test_replayed_base_heartbeats_do_not_keep_a_silent_base_alive(rig):
    # record the base's heartbeats for a second, silence the base, then play the recording back in a loop:
    # each frame's counter moves, but its echo names host heartbeats older than the link timeout
    r = rig()
    recorder = can.Bus(interface="virtual", channel=r.channel)
    h = r.robot.navigate(Pose2D(8.0, 2.0, 0.0))
    r.run(1.0)
    codec, recorded = FrameCodec(), []
    while (msg := recorder.recv(timeout=0.0)) is not None:
        if (d := codec.decode(msg)) is not None and d[0] == "A1_BaseHeartbeat":
            recorded.append(msg)
    assert len(recorded) >= 15 and r.robot.last_command != (0.0, 0.0, 0.0)
    r.emu.silent_heartbeat = True
    r.run(1.0)                                      # the recording is now older than heartbeat_timeout (0.5 s)
    try:
        for i in range(200):
            recorder.send(recorded[i % len(recorded)])
            r.run(0.01)
    finally:
        recorder.shutdown()
    assert r.robot.counters()["replayed_heartbeats"] >= 190
    assert r.robot.last_command == (0.0, 0.0, 0.0)
    assert h.status is NavStatus.FAILED and h.reason is FailureReason.COMMS_LOST


FOREIGN_IDS = (0x555, 0x123, 0x7FF, 0x010)      # ids the base does not send (0x010: the host's own heartbeat)


def test_a_flood_of_unknown_ids_does_not_starve_odometry():
    # 5000 frames of foreign ids queued ahead of every odometry frame: five times the known-frame budget
    ch = channel()
    host = CanBaseAdapter(CanConfig(channel=ch))
    base, flood = can.Bus(interface="virtual", channel=ch), can.Bus(interface="virtual", channel=ch)
    codec = FrameCodec()
    try:
        for k in range(3):
            for i in range(5000):
                flood.send(can.Message(arbitration_id=FOREIGN_IDS[i % 4], data=b"\0" * 8, is_extended_id=False))
            base.send(codec.encode("A1_OdomPose", {"x": 1.0 + k, "y": 2.0, "yaw": 0.0}))
            host.poll(0.05 * (k + 1))
            odom = host.odometry()
            assert odom is not None and odom.x == pytest.approx(1.0 + k)
            assert odom.stamp == pytest.approx(0.05 * (k + 1))
        c = host.counters()
        assert c["dropped_frames"] >= 15000 and c["rx_A1_OdomPose"] == 3 and c["overruns"] == 0
    finally:
        for bus in (base, flood):
            bus.shutdown()
        host.close()


class _KernelFilteredBus(can.BusABC):
    """A bus whose interface applies acceptance filters below python-can (as socketcan does in the kernel)."""

    def __init__(self):
        super().__init__(channel="k")
        self.applied = None

    def _apply_filters(self, filters):
        self.applied = filters

    def _recv_internal(self, timeout):
        return None, True

    def send(self, msg, timeout=None):
        pass


def test_the_base_ids_are_filtered_below_python_can_where_the_interface_can():
    bus = _KernelFilteredBus()
    host = CanBaseAdapter(CanConfig(channel="k"), bus=bus)
    ids = {f["can_id"] for f in bus.applied}
    assert host.filtered_below and ids == {0x011, 0x200, 0x201, 0x300}
    virtual = CanBaseAdapter(CanConfig(channel=channel()))
    assert not virtual.filtered_below        # software filters would end a zero-timeout drain early
    virtual.close()
