#!/usr/bin/env bash
# The real ROS 2 command-line tools for the tests (ros2 launch/run/param/lifecycle, mcap).
#
# * A `ros2` with `ros2 launch` on PATH (a sourced /opt/ros/jazzy): nothing to do; the
#   tests use it (vdc_testing.rostools). Install `mcap` (the foxglove CLI) beside it.
# * Otherwise, for a Jazzy made of PyPI wheels, which has neither: ros2cli 0.32, launch
#   3.4, launch_ros 0.26 and the mcap CLI are built from their upstream sources into
#   .ros-tools/ (git-ignored; about 5 minutes the first time, then idempotent). The sources
#   come from VDC_ROS_TOOLS_SRC, or ../shared/ros-tools beside the project, or
#   /work/shared/ros-tools (their setup.sh; see its README).
#
# Where CI is set, a missing source is an error: in CI the real-tool tests never skip.
# Usage: tools/setup_ros_tools.sh   (`make test` calls it)
set -euo pipefail
ROOT=$(cd "$(dirname "$0")/.." && pwd)
cd "$ROOT"
if command -v ros2 >/dev/null && ros2 launch --help >/dev/null 2>&1; then
  echo "setup_ros_tools: using $(command -v ros2)"
  exit 0
fi
for src in "${VDC_ROS_TOOLS_SRC:-}" "$ROOT/../shared/ros-tools" /work/shared/ros-tools; do
  if [ -n "$src" ] && [ -x "$src/setup.sh" ]; then
    echo "setup_ros_tools: building the tools from $src into .ros-tools"
    PROJECT=$ROOT PYTHON=${PYTHON:-python3} "$src/setup.sh" "$ROOT/.ros-tools"
    exit 0
  fi
done
msg="no ros2 with 'ros2 launch' on PATH and no ros-tools sources (set VDC_ROS_TOOLS_SRC)"
if [ -n "${CI:-}" ]; then echo "setup_ros_tools: ERROR: $msg" >&2; exit 1; fi
echo "setup_ros_tools: $msg; the tests of the real tools will be skipped" >&2
