"""What tests and benchmarks of live_bt and of its robot plugins share: fakes, small worlds, the plugin contract.

``fakes`` (FakeRobot, FakeServer), ``contract`` (RobotPluginContract, check_robot_plugin), ``worlds`` (hand-made
worlds and a driving loop), ``grids`` (synthetic occupancy grids), ``scans`` (ray-cast laser scans),
``ros_standins`` (a Nav2-like navigator over ROS 2; needs rclpy when built). No module here imports pytest
at import time: pytest is a test extra, not a dependency of live_bt.
"""

from .contract import ContractViolation, RobotPluginContract, check_robot_plugin
from .fakes import FakeHandle, FakePlan, FakeRobot, FakeServer

__all__ = ["ContractViolation", "FakeHandle", "FakePlan", "FakeRobot", "FakeServer", "RobotPluginContract",
           "check_robot_plugin"]
