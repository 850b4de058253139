"""The ros2 command line verbs over rclpy: the `pacts-ros` command (see cli.py)."""
