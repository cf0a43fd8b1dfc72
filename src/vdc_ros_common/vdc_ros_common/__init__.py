"""ROS plumbing shared by the nodes; besides the node files, nothing else imports rclpy."""
