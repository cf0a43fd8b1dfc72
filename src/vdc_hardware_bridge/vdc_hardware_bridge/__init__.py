"""Hardware bridge: UDP protocol, calibration and fail-safes (no ROS), bridge node, emulator."""
