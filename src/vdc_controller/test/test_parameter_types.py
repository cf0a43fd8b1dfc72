"""A value of the wrong type, through the real ``ros2 run`` and ``ros2 param set``.

Both refusals name the parameter, the type it takes and the value given; an integer for a
float parameter is still stored as a float (docs/node_graph.md). The tools come from
``vdc_testing.rostools``: a ``ros2`` on PATH, else the project's ``.ros-tools``.
"""

import os
import signal
import subprocess
import time

import pytest

if not os.environ.get('CI'):
    pytest.importorskip('rclpy', reason='needs ROS 2: run through make test')

from vdc_testing import rostools  # noqa: E402

pytestmark = pytest.mark.ros
NODE = '/vdc_controller'


def ros2(*args: str, timeout: float = 120.0) -> subprocess.CompletedProcess[str]:
    """One real ``ros2`` command.

    The ``param`` verbs run without the daemon (nothing left behind) and are repeated while
    discovery has not found the node yet (``Node not found``), until ``timeout``.
    """
    if args[0] == 'param':
        args = (args[0], args[1], *args[2:])
    deadline = time.monotonic() + timeout
    while True:
        done = subprocess.run(['ros2', *args], env=rostools.ros2_env(), capture_output=True,
                              text=True, timeout=timeout, check=False)
        if 'Node not found' not in done.stdout + done.stderr or time.monotonic() > deadline:
            return done


def test_start_up_refuses_a_string_for_a_float_naming_it():
    rostools.require_tools()
    run = ros2('run', 'vdc_controller', 'vdc_controller', '--ros-args', '-p', 'pid.kp:=abc')
    out = run.stdout + run.stderr
    assert run.returncode == 2, out
    assert 'pid.kp' in out and 'abc' in out, out
    assert 'Traceback' not in out, out


def test_run_time_refusal_names_the_parameter_the_type_and_the_value(tmp_path):
    rostools.require_tools()
    log = tmp_path / 'controller.log'
    with log.open('w') as out:  # a session of its own: stopped as a group, like Ctrl-C
        node = subprocess.Popen(
            ['ros2', 'run', 'vdc_controller', 'vdc_controller', '--ros-args', '-p',
             'pid.kp:=5.0'], env=rostools.ros2_env(), stdout=out, stderr=subprocess.STDOUT,
            start_new_session=True)
    try:
        deadline = time.monotonic() + 120.0
        while True:  # until the node answers on its parameter services
            got = ros2('param', 'get', NODE, 'pid.kp')
            if got.returncode == 0 and '5.0' in got.stdout:
                break
            assert node.poll() is None and time.monotonic() < deadline, (got.stdout,
                                                                         got.stderr)
        refused = ros2('param', 'set', NODE, 'pid.kp', 'abc')
        text = refused.stdout + refused.stderr
        assert 'Setting parameter failed' in text, text
        assert "parameter pid.kp = 'abc': wrong type, expected a float" in text, text
        assert 'Wrong parameter type' not in text, text
        kept = ros2('param', 'get', NODE, 'pid.kp')
        assert 'Double value is: 5.0' in kept.stdout, kept.stdout + kept.stderr
        listed = ros2('param', 'set', NODE, 'adaptation.rho', 'hello')
        text = listed.stdout + listed.stderr
        assert ("parameter adaptation.rho = 'hello': wrong type, expected a list of floats"
                in text), text
        taken = ros2('param', 'set', NODE, 'pid.kp', '6')  # an int: a float
        assert 'Set parameter successful' in taken.stdout, taken.stdout + taken.stderr
        now = ros2('param', 'get', NODE, 'pid.kp')
        assert 'Double value is: 6.0' in now.stdout, now.stdout + now.stderr
        described = ros2('param', 'describe', NODE, 'pid.kp')
        assert 'Type: double' in described.stdout, described.stdout + described.stderr
    finally:
        os.killpg(node.pid, signal.SIGINT)
        try:
            node.wait(timeout=30.0)
        except subprocess.TimeoutExpired:
            os.killpg(node.pid, signal.SIGKILL)
            node.wait()
    text = log.read_text(errors='replace')
    assert node.returncode == 0, text
    assert "parameter change refused: parameter pid.kp = 'abc'" in text, text
