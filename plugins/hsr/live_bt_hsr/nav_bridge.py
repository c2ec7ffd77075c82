"""Sending goals to the robot's navigator: Nav2's NavigateToPose action, or the topic interface it also serves.

Topic interface (what Nav2's bt_navigator offers besides the action): the goal goes on ``goal_pose``
(geometry_msgs/PoseStamped); progress is read from the action's status topic
``navigate_to_pose/_action/status`` (action_msgs/GoalStatusArray): our goal is the first goal id the
navigator lists after we published; cancelling goes through the ``navigate_to_pose/_action/cancel_goal``
service (action_msgs/srv/CancelGoal; while our goal is not listed yet, an all-zero goal id cancels
every goal, unless a newer goal of ours was sent: that one preempts it). A goal is published only once
the navigator subscribes to the goal topic, so it is not lost during discovery.

The action path (``nav2_msgs`` importable) sends NavigateToPose goals with rclpy's ActionClient. It is
not exercised by the tests: nav2_msgs is not on PyPI.

Both keep one ``GoalRecord`` per goal, updated from the spin thread under the node's lock; ``status``
holds the action_msgs/GoalStatus code (None until the navigator has acknowledged the goal).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

from live_bt.geometry import Pose2D
from live_bt.ros2.convert import nav2_available, pose_stamped

# action_msgs/GoalStatus codes
UNKNOWN, ACCEPTED, EXECUTING, CANCELING, SUCCEEDED, CANCELED, ABORTED = range(7)
TERMINAL = (SUCCEEDED, CANCELED, ABORTED)


@dataclass
class GoalRecord:
    """One goal as sent to the navigator."""

    pose: Pose2D
    stamp: float
    sent: bool = False
    goal_id: bytes | None = None
    status: int | None = None
    cancel_requested: bool = False
    cancel_sent: bool = False
    handle: Any = field(default=None, repr=False)   # action path: the rclpy ClientGoalHandle


class GoalBook:
    """What both navigators share: the recent goals, and send / cancel as requests that ``tick()`` carries out."""

    ros: Any
    goals: list[GoalRecord]

    def send(self, pose: Pose2D, stamp: float) -> GoalRecord:
        rec = GoalRecord(pose, stamp)
        with self.ros.lock:
            self.goals = [g for g in self.goals if g.status not in TERMINAL][-8:] + [rec]
        self.tick()
        return rec

    def cancel(self, rec: GoalRecord) -> None:
        with self.ros.lock:
            rec.cancel_requested = True
        self.tick()

    def tick(self) -> None:
        """Send what is pending (goals, cancel requests) once the navigator can take it."""
        raise NotImplementedError


class TopicNavigator(GoalBook):
    """goal_pose + GoalStatusArray + CancelGoal (see the module docstring)."""

    def __init__(self, ros, params):
        # ROS messages: imported on use, so live_bt imports without ROS
        from action_msgs.msg import GoalStatusArray
        from action_msgs.srv import CancelGoal
        from geometry_msgs.msg import PoseStamped

        node = ros.node
        self.ros, self.params = ros, params
        self._CancelGoal = CancelGoal
        self.goal_pub = node.create_publisher(PoseStamped, params.goal_topic, params.qos_depth)
        node.create_subscription(GoalStatusArray, params.status_topic, self._on_status, params.qos_depth)
        self.cancel_client = node.create_client(CancelGoal, params.cancel_service)
        self.known_ids: set[bytes] = set()
        self.goals: list[GoalRecord] = []
        self.status_messages = 0

    def tick(self) -> None:
        """Publish goals once the navigator listens; send pending cancels once the service is there."""
        with self.ros.lock:
            for rec in self.goals:
                if rec.cancel_requested and not rec.sent:
                    rec.sent = rec.cancel_sent = True   # never published: nothing to cancel
                    rec.status = CANCELED
                elif not rec.sent and self.goal_pub.get_subscription_count() > 0:
                    self.goal_pub.publish(pose_stamped(rec.pose, rec.stamp, self.params.map_frame))
                    rec.sent = True
                elif rec.cancel_requested and not rec.cancel_sent and rec.status not in TERMINAL:
                    if rec.goal_id is None and rec is not self.goals[-1]:
                        rec.cancel_sent = True   # a newer goal preempts it: a cancel-all would hit the newer one
                    elif self.cancel_client.service_is_ready():
                        req = self._CancelGoal.Request()
                        if rec.goal_id is not None:
                            req.goal_info.goal_id.uuid = list(rec.goal_id)
                        # else: all-zero id and stamp = cancel every goal (ours is not identified yet)
                        self.cancel_client.call_async(req)
                        rec.cancel_sent = True

    def _on_status(self, msg) -> None:
        with self.ros.lock:
            self.status_messages += 1
            by_id = {g.goal_id: g for g in self.goals if g.goal_id is not None}
            for st in msg.status_list:
                uid = bytes(st.goal_info.goal_id.uuid)
                rec = by_id.get(uid)
                if rec is None and uid not in self.known_ids:
                    self.known_ids.add(uid)
                    rec = next((g for g in self.goals if g.sent and g.goal_id is None and g.status is None), None)
                    if rec is not None:
                        rec.goal_id = uid
                        by_id[uid] = rec
                if rec is not None and (rec.status not in TERMINAL):
                    rec.status = int(st.status)
        self.tick()


class ActionNavigator(GoalBook):
    """Nav2's NavigateToPose action through rclpy's ActionClient (needs nav2_msgs)."""

    def __init__(self, ros, params):
        # nav2_msgs and rclpy: imported on use, so live_bt imports without ROS
        from nav2_msgs.action import NavigateToPose
        from rclpy.action import ActionClient

        self.ros, self.params = ros, params
        self._Goal = NavigateToPose.Goal
        self.client = ActionClient(ros.node, NavigateToPose, params.action_name)
        self.goals: list[GoalRecord] = []

    def tick(self) -> None:
        with self.ros.lock:
            for rec in self.goals:
                if rec.cancel_requested and not rec.sent:
                    rec.sent = rec.cancel_sent = True
                    rec.status = CANCELED
                elif not rec.sent and self.client.server_is_ready():
                    goal = self._Goal()
                    goal.pose = pose_stamped(rec.pose, rec.stamp, self.params.map_frame)
                    rec.sent = True
                    self.client.send_goal_async(goal).add_done_callback(lambda f, r=rec: self._accepted(r, f))
                elif rec.cancel_requested and not rec.cancel_sent and rec.handle is not None:
                    rec.cancel_sent = True
                    rec.handle.cancel_goal_async()

    def _accepted(self, rec: GoalRecord, future) -> None:
        handle = future.result()
        with self.ros.lock:
            if handle is None or not handle.accepted:
                rec.status = ABORTED
                return
            rec.handle, rec.goal_id = handle, bytes(handle.goal_id.uuid)
            rec.status = EXECUTING
        handle.get_result_async().add_done_callback(lambda f, r=rec: self._result(r, f))
        self.tick()

    def _result(self, rec: GoalRecord, future) -> None:
        res = future.result()
        with self.ros.lock:
            rec.status = int(res.status) if res is not None else ABORTED


def make_navigator(ros, params):
    """The action client when asked for (or 'auto' and nav2_msgs imports), else the topic interface."""
    if params.nav == "action" or (params.nav == "auto" and nav2_available()):
        return ActionNavigator(ros, params)
    return TopicNavigator(ros, params)
