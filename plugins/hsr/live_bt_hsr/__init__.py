"""Toyota HSR robot plugin: navigation goals to Nav2 (or move_base-like topic interface) over ROS 2 (rclpy)."""
