"""The real-time launch at rig priority, under a load on every core: it stops, and it says so.

What a user types: ``ros2 launch vdc_bringup thesis_experiment.launch.py law:=vdc_adaptive
mode:=realtime realtime:=true`` (the real ``ros2`` CLI, ``vdc_testing.rostools``), plant and
controller at SCHED_FIFO 50, both cores kept busy by ``vdc_testing.load``. Then:

- a Ctrl-C (SIGINT to the process group), or one SIGINT or SIGTERM to the ``ros2 launch``
  process alone, ends every process the launch started, without ``ros2 launch``
  escalating to SIGTERM or SIGKILL, and leaves a bag that ``mcap doctor`` passes. The
  bound here is one a slow host meets (launch's own SIGTERM comes 5 s after its SIGINT);
  the 1 s figure is measured in ``bench/bench_stop.py``;
- a controller that stops answering (SIGSTOP) is reported by the plant on /diagnostics
  (ticks unanswered), and its dead-man puts the valve at 0 V once the last command is
  ``sim.command_timeout`` old, not later than the tick that finds it so.

Every wait is on a condition (a log line, a message, a process gone).
"""

import os
import re
import signal
import time
from pathlib import Path

import pytest

if not os.environ.get('CI'):
    pytest.importorskip('rclpy', reason='needs ROS 2: run through make test')

from vdc_testing.launch_run import LOOP_STARTED, RealtimeLaunch, session_pids  # noqa: E402
from vdc_testing.load import BackgroundLoad  # noqa: E402
from vdc_testing.probe_node import Probe, status_values  # noqa: E402
from vdc_testing.rostools import mcap_doctor, require_tools, ros2_env  # noqa: E402

pytestmark = pytest.mark.ros
ROOT = Path(__file__).resolve().parents[3]
#: Every process of the launch is gone this long after the signal, on a slow loaded host
#: [s]: below ros2 launch's own escalation (SIGTERM 5 s after its SIGINT).
STOP_BOUND = 4.5
START_TIMEOUT = 180.0  # [s] the plant's start (its model's compilation) on a slow host
#: The plant's command timeout (config/plant.yaml sim.command_timeout) [s].
COMMAND_TIMEOUT = 0.02


@pytest.fixture(scope='module')
def tools_env() -> dict[str, str]:
    require_tools()  # a skip on a developer's machine without them, a failure in CI
    return ros2_env()


@pytest.fixture
def load():
    with BackgroundLoad(duration=300.0) as background:
        yield background


def started(tmp: Path, duration: float) -> RealtimeLaunch:
    """The launch, its loop running and the recorder recording the run."""
    run = RealtimeLaunch(ROOT, tmp, duration=duration)
    run.start()
    assert run.wait_for(LOOP_STARTED, START_TIMEOUT), run.text()[-4000:]
    assert run.wait_for(r'\[recorder\]: run started at stamp', START_TIMEOUT), (
        run.text()[-4000:])
    assert run.proc is not None and run.proc.poll() is None, run.text()[-4000:]
    return run


@pytest.mark.parametrize('signum, group', [
    (signal.SIGINT, True), (signal.SIGINT, False), (signal.SIGTERM, False)],
    ids=['ctrl-c to the group', 'SIGINT to ros2 launch', 'SIGTERM to ros2 launch'])
def test_a_signal_to_ros2_launch_stops_the_real_time_graph(tmp_path, tools_env, load, signum,
                                                           group):
    run = started(tmp_path, duration=120.0)  # only the signal ends it
    try:
        result = run.stop(signum, STOP_BOUND, group)
    finally:
        run.kill()
    assert result.seconds is not None, (
        f'still running {STOP_BOUND:g} s after {result.signal}: {result.survivors}\n'
        + run.text()[-4000:])
    assert not result.escalated, run.text()[-4000:]
    assert result.bag is not None
    doctor = mcap_doctor(result.bag)
    assert doctor.returncode == 0, doctor.stdout + doctor.stderr
    log = run.text()
    assert 'Traceback' not in log, log[-4000:]


def test_a_controller_that_stops_answering_is_reported_and_the_valve_held(tmp_path, tools_env,
                                                                          load):
    probe = Probe(watch=('diagnostics',))
    run = started(tmp_path, duration=120.0)
    try:
        found = re.search(r'\[vdc_controller-\d+\]: process started with pid \[(\d+)\]',
                          run.text())
        assert found is not None, run.text()[-4000:]
        controller = int(found.group(1))
        assert controller in session_pids(run.proc.pid), run.text()[-4000:]
        # The loop closed, the dead-man released (the plant's summary says 'running').
        assert probe.diagnostic(time.monotonic(), 'hydraulic_plant_sim', 'running',
                                START_TIMEOUT) is not None, run.text()[-4000:]
        t_stop, wall_stop = time.monotonic(), time.time()
        os.kill(controller, signal.SIGSTOP)
        behind = probe.diagnostic(t_stop, 'hydraulic_plant_sim', 'loop behind', 30.0)
        # The dead-man's own event, or (engaged already when the controller stopped, a loaded
        # host's late commands) the once-a-second summary that reports it.
        deadman = probe.diagnostic(t_stop, 'hydraulic_plant_sim', 'dead-man', 30.0)
        os.kill(controller, signal.SIGCONT)
        result = run.stop(signal.SIGINT, STOP_BOUND)
    finally:
        probe.close()
        run.kill()
    assert behind is not None, 'no report of the unanswered ticks:\n' + run.text()[-4000:]
    stamp = behind[1].header.stamp
    assert stamp.sec + stamp.nanosec * 1e-9 - wall_stop <= 1.0, status_values(behind[1])
    assert deadman is not None, 'no dead-man event:\n' + run.text()[-4000:]
    values = status_values(deadman[1])
    assert float(values['applied voltage [V]']) == 0.0, values
    # Engaged by the first tick at which the last command was older than the timeout.
    if 'command age [s]' in values:
        assert COMMAND_TIMEOUT < float(values['command age [s]']) <= (
            COMMAND_TIMEOUT + float(values['tick interval [s]'])), values
    assert result.seconds is not None and not result.escalated, run.text()[-4000:]
    assert result.bag is not None and mcap_doctor(result.bag).returncode == 0
