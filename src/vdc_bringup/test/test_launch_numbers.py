"""Numeric launch arguments as people type them, through the real ``ros2 launch``.

launch_ros reads a substitution's text with plain PyYAML, for which ``5e-1`` is a string,
but it writes that string unquoted into the node's parameter file, where rcl's parser reads
it as a double: the nodes get the float. This holds that down for the forms a person types.
The tools come from ``vdc_testing.rostools``.
"""

import os
import subprocess

import pytest

if not os.environ.get('CI'):
    pytest.importorskip('rclpy', reason='needs ROS 2: run through make test')

from vdc_testing import rostools  # noqa: E402

pytestmark = pytest.mark.ros


@pytest.mark.parametrize('typed, ticks', [('5e-1', 500), ('1', 1000)])
def test_launch_runs_the_duration_typed_in_any_number_form(typed, ticks):
    rostools.require_tools()
    run = subprocess.run(
        ['ros2', 'launch', 'vdc_bringup', 'thesis_experiment.launch.py', f'duration:={typed}',
         'record:=false', 'robot_state_publisher:=false'],
        env=rostools.ros2_env(), capture_output=True, text=True, timeout=600, check=False)
    out = run.stdout + run.stderr
    assert run.returncode == 0, out[-4000:]
    assert f'run complete: {ticks} ticks' in out, out[-4000:]
    assert 'expected a float' not in out and 'ERROR' not in out, out[-4000:]
