"""Pure building blocks (no ROS): units, modes, valve guard, start gate."""
