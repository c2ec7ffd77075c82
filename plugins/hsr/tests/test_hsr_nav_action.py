"""The HSR plugin's NavigateToPose action path, against a fake ActionClient (nav2_msgs is not on PyPI).

No DDS: rclpy's ActionClient is replaced by a fake that records goals and lets the test resolve the
goal-acceptance and result futures, so the bookkeeping of ActionNavigator (send when the server is
ready, acceptance, result status, cancel) is checked; the real action transport is not.
"""

from __future__ import annotations

import sys
import threading
import types
from types import SimpleNamespace

import pytest

from live_bt.geometry import Pose2D

pytest.importorskip("rclpy.action", reason="rclpy missing: pip install 'live-bt[ros]'")


class FakeFuture:
    def __init__(self):
        self.callbacks, self.value = [], None

    def add_done_callback(self, cb):
        self.callbacks.append(cb)

    def resolve(self, value):
        self.value = value
        for cb in self.callbacks:
            cb(self)

    def result(self):
        return self.value


class FakeGoalHandle:
    def __init__(self, accepted=True):
        self.accepted = accepted
        self.goal_id = SimpleNamespace(uuid=list(range(16)))
        self.result_future = FakeFuture()
        self.cancelled = 0

    def get_result_async(self):
        return self.result_future

    def cancel_goal_async(self):
        self.cancelled += 1
        return FakeFuture()


class FakeActionClient:
    ready = False
    instances: list = []

    def __init__(self, node, action_type, name):
        self.action_type, self.name, self.sent = action_type, name, []
        FakeActionClient.instances.append(self)

    def server_is_ready(self):
        return FakeActionClient.ready

    def send_goal_async(self, goal):
        fut = FakeFuture()
        self.sent.append((goal, fut))
        return fut


@pytest.fixture
def navigator(monkeypatch):
    import rclpy.action

    class NavigateToPose:
        class Goal:
            pose = None

    pkg, act = types.ModuleType("nav2_msgs"), types.ModuleType("nav2_msgs.action")
    act.NavigateToPose = NavigateToPose
    pkg.action = act
    monkeypatch.setitem(sys.modules, "nav2_msgs", pkg)
    monkeypatch.setitem(sys.modules, "nav2_msgs.action", act)
    monkeypatch.setattr(rclpy.action, "ActionClient", FakeActionClient)
    FakeActionClient.ready, FakeActionClient.instances = False, []
    from live_bt_hsr.config import HsrParams
    from live_bt_hsr.nav_bridge import ActionNavigator, make_navigator, nav2_available

    assert nav2_available()
    nav = make_navigator(SimpleNamespace(node=None, lock=threading.RLock()), HsrParams())
    assert isinstance(nav, ActionNavigator), "auto picks the action when nav2_msgs imports"
    return nav, FakeActionClient.instances[-1]


def test_goal_waits_for_the_server_then_follows_acceptance_and_result(navigator):
    from live_bt_hsr.nav_bridge import EXECUTING, SUCCEEDED

    nav, client = navigator
    assert client.name == "navigate_to_pose"
    rec = nav.send(Pose2D(1.0, 2.0, 0.5), 3.0)
    assert client.sent == [] and not rec.sent, "no server yet: the goal waits"
    FakeActionClient.ready = True
    nav.tick()
    (goal, fut), = client.sent
    assert goal.pose.header.frame_id == "map" and goal.pose.pose.position.x == 1.0
    handle = FakeGoalHandle()
    fut.resolve(handle)
    assert rec.status == EXECUTING and rec.goal_id == bytes(range(16))
    handle.result_future.resolve(SimpleNamespace(status=SUCCEEDED))
    assert rec.status == SUCCEEDED


def test_rejected_goal_is_aborted_and_cancel_reaches_the_handle(navigator):
    from live_bt_hsr.nav_bridge import ABORTED, CANCELED

    nav, client = navigator
    FakeActionClient.ready = True
    rejected = nav.send(Pose2D(0.0, 0.0, 0.0), 0.0)
    client.sent[-1][1].resolve(FakeGoalHandle(accepted=False))
    assert rejected.status == ABORTED
    rec = nav.send(Pose2D(5.0, 0.0, 0.0), 1.0)
    handle = FakeGoalHandle()
    client.sent[-1][1].resolve(handle)
    nav.cancel(rec)
    assert handle.cancelled == 1
    nav.cancel(rec)
    assert handle.cancelled == 1, "one cancel request per goal"
    FakeActionClient.ready = False
    never = nav.send(Pose2D(9.0, 0.0, 0.0), 2.0)
    nav.cancel(never)
    FakeActionClient.ready = True
    nav.tick()
    assert never.status == CANCELED and len(client.sent) == 2, "a goal cancelled before it was sent is never sent"
