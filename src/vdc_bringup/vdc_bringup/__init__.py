"""Experiments wiring plant, controllers and references together (no ROS imports)."""
