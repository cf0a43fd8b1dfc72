"""Experiments without ROS: closed loop, offline, Z-N, metrics, analysis."""
