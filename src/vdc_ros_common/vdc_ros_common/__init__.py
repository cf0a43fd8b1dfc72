"""ROS plumbing shared by the suite's nodes: the one package besides the nodes that imports rclpy."""
