"""Bag tools: bag I/O without ROS, recorder and replay nodes, recover."""
