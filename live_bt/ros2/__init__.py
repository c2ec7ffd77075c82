"""ROS 2 layer of live_bt: rclpy plumbing, message conversions, the networked search server, the commands.

Nothing here imports rclpy at package import time: every module that needs it calls
``live_bt.ros2.ros_node.require_rclpy()`` when it is used, so live_bt stays usable without ROS.
"""

from ..errors import LiveBtError

INSTALL_HINT = ("the ROS 2 layer needs rclpy and the message packages: pip install 'live-bt[ros]' "
                "(or source a ROS 2 Jazzy install)")


class RosUnavailableError(ImportError, LiveBtError):
    """rclpy or a ROS message package is missing; the message says what to install."""
