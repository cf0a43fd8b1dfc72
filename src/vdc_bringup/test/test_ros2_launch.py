"""The launch file under the real ``ros2 launch``, as a user types it.

Each test starts ``ros2 launch vdc_bringup thesis_experiment.launch.py`` with the printed
arguments (``vdc_testing.rostools``: the real ros2cli, launch and launch_ros), and then
looks at what a user would see: the exit code and the log, the processes that are still
alive (every process of a launch carries a marker in its environment, so the test finds
them whoever their parent is by then), ``ros2 node list``, and the bag under
``mcap doctor``. Waits are on conditions (a log line, a process gone); the deadlines are
failure guards sized for a slow host.
"""

from __future__ import annotations

import os
import signal
import subprocess
import time
import uuid
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import pytest

from vdc_bags import bagio
from vdc_testing import rostools

pytestmark = pytest.mark.ros

LAUNCH = ['ros2', 'launch', 'vdc_bringup', 'thesis_experiment.launch.py']
#: A failure guard for a launch to start, run or end, on a slow host [s].
DEADLINE = 240.0
#: After the launch has ended, none of its processes may be alive this much later [s].
ORPHAN_GRACE = 2.0
#: What the graph's plant (or bridge) logs once every node is there.
READY = 'graph ready'


def wait_for(condition: Callable[[], object], timeout: float, what: str) -> object:
    """Poll ``condition`` until it is truthy; fail naming ``what`` after ``timeout`` s."""
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        value = condition()
        if value:
            return value
        time.sleep(0.05)
    raise AssertionError(f'{what}: not within {timeout:g} s')


def marked(marker: str) -> list[tuple[int, str]]:
    """(pid, command line) of every live process whose environment holds ``marker``."""
    found = []
    for entry in Path('/proc').iterdir():
        if not entry.name.isdigit():
            continue
        try:
            if marker.encode() not in (entry / 'environ').read_bytes():
                continue
            state = (entry / 'stat').read_text().rsplit(')', 1)[1].split()[0]
            cmdline = (entry / 'cmdline').read_bytes().replace(b'\0', b' ').decode()
        except OSError:
            continue
        if state != 'Z':
            found.append((int(entry.name), cmdline.strip()))
    return found


@dataclass
class Launch:
    """One ``ros2 launch`` process, its log and its marker."""

    proc: subprocess.Popen[bytes]
    log: Path
    marker: str

    def text(self) -> str:
        return self.log.read_text(errors='replace')

    def wait(self, timeout: float = DEADLINE) -> int:
        try:
            return self.proc.wait(timeout=timeout)
        except subprocess.TimeoutExpired:
            raise AssertionError(f'ros2 launch did not end in {timeout:g} s:\n'
                                 f'{self.text()[-4000:]}') from None

    def survivors(self) -> list[tuple[int, str]]:
        return marked(self.marker)

    def kill_all(self) -> None:
        for pid, _ in self.survivors():
            try:
                os.kill(pid, signal.SIGKILL)
            except ProcessLookupError:
                pass


@pytest.fixture
def launch(tmp_path: Path):
    """Start ``ros2 launch`` with arguments; every process it leaves is killed afterwards."""
    rostools.require_tools()
    started: list[Launch] = []

    def start(*args: str, name: str = 'launch') -> Launch:
        marker = f'VDC_TEST_LAUNCH={uuid.uuid4().hex}'
        key, value = marker.split('=')
        log = tmp_path / f'{name}.log'
        with log.open('wb') as out:
            proc = subprocess.Popen([*LAUNCH, *args], env=rostools.ros2_env({key: value}),
                                    stdout=out, stderr=subprocess.STDOUT, cwd=tmp_path,
                                    start_new_session=True)
        started.append(Launch(proc, log, marker))
        return started[-1]

    yield start
    for item in started:
        if item.proc.poll() is None:
            item.proc.kill()
        item.kill_all()


def assert_nothing_survives(run: Launch) -> None:
    """No process of ``run`` alive ``ORPHAN_GRACE`` s after ``ros2 launch`` ended."""
    deadline = time.monotonic() + ORPHAN_GRACE
    while run.survivors() and time.monotonic() < deadline:
        time.sleep(0.05)
    assert run.survivors() == [], f'alive {ORPHAN_GRACE:g} s after the launch ended:\n' \
                                  f'{run.survivors()}\n{run.text()[-3000:]}'


def assert_valid_bag(bag: Path, text: str, started: bool = True) -> int:
    """The bag passes ``mcap doctor``, has its metadata.yaml, and the log names its count.

    ``started`` false: a recorder stopped before it created its bag leaves none at all.
    """
    if not started and not bag.exists():
        assert '[recorder] closed' not in text, text[-3000:]
        return 0
    files = sorted(bag.glob('*.mcap'))
    assert len(files) == 1, (list(bag.iterdir()) if bag.exists() else 'no bag', text[-3000:])
    doctor = rostools.mcap_doctor(files[0])
    assert doctor.returncode == 0, doctor.stdout + doctor.stderr
    assert bagio.has_metadata(bag), list(bag.iterdir())
    total = sum(bagio.topic_counts(files[0]).values())
    assert f'[recorder] closed {bag}: {total} messages' in text, text[-3000:]
    return total


@pytest.mark.parametrize('argument, words', [
    ('target:=foo', "target:='foo': must be one of sim, emulator, hardware"),
    ('loop:=one', "loop:='one': must be one of separate, composed"),
    ('record:=maybe', "record:='maybe': must be true or false"),
    ('realtime:=yes', "realtime:='yes': must be true or false"),
    ('mode:=fast', "mode = 'fast': must be lockstep | realtime"),
    ('duration:=-1', "duration:='-1': must be a number of seconds >= 0"),
    ('namespace:=arm1', "namespace:='arm1': must be an absolute ROS namespace"),
])
def test_a_bad_argument_is_refused_before_any_process_starts(launch, argument, words):
    run = launch('record:=false', argument)  # the later of two values wins
    assert run.wait() == 1
    text = run.text()
    assert words in text, text
    assert 'process started' not in text, text
    assert_nothing_survives(run)


@pytest.mark.parametrize('graph_args', [
    ('target:=sim',),
    ('loop:=composed',),
    ('target:=emulator',),
    ('mode:=realtime', 'duration:=5.0'),
    ('target:=hardware', 'mode:=realtime'),
    ('namespace:=/arm1',),
], ids=lambda args: ' '.join(args))
def test_a_graph_that_fails_at_start_leaves_no_process_and_a_valid_bag(launch, tmp_path,
                                                                       graph_args):
    """``law:=no_such_law``: the controller (or the composed loop) exits 2 at start."""
    bag = tmp_path / 'bag'
    run = launch(*graph_args, 'law:=no_such_law', f'bag:={bag}')
    assert run.wait() == 1
    text = run.text()
    assert "law = 'no_such_law': must be one of" in text, text[-3000:]
    assert_nothing_survives(run)
    # The controller's exit may stop the recorder before it has created its bag (no bag,
    # nothing broken) or after (a valid bag, maybe empty).
    assert_valid_bag(bag, text, started=False)


def test_a_sigkill_of_ros2_launch_stops_every_node_and_the_bag_is_finalised(launch,
                                                                           tmp_path):
    bag = tmp_path / 'bag'
    run = launch('duration:=600', f'bag:={bag}')
    wait_for(lambda: READY in run.text() or run.proc.poll() is not None, DEADLINE,
             'the graph to start')
    assert run.proc.poll() is None, run.text()[-3000:]
    nodes = len(run.survivors())
    run.proc.send_signal(signal.SIGKILL)
    run.wait()
    wait_for(lambda: not run.survivors(), 30.0,
             f'the {nodes} processes of a SIGKILLed launch to stop')
    files = sorted(bag.glob('*.mcap'))
    doctor = rostools.mcap_doctor(files[0])
    assert doctor.returncode == 0, doctor.stdout + doctor.stderr
    assert bagio.has_metadata(bag)


def ros2(*args: str, timeout: float = 60.0) -> str:
    """A real ``ros2`` command's output (it must succeed)."""
    result = subprocess.run(['ros2', *args], env=rostools.ros2_env(), capture_output=True,
                            text=True, timeout=timeout, check=False)
    assert result.returncode == 0, result.stdout + result.stderr
    return result.stdout


def node_names() -> list[str]:
    return [line.strip() for line in ros2('node', 'list', '--no-daemon').splitlines()
            if line.strip()]


@pytest.mark.parametrize('namespace', ['', '/arm1'])
def test_every_node_name_is_unique_and_ctrl_c_leaves_a_valid_bag(launch, tmp_path,
                                                                 namespace):
    bag = tmp_path / 'bag'
    run = launch('duration:=600', f'bag:={bag}',
                 *([f'namespace:={namespace}'] if namespace else []))
    wait_for(lambda: READY in run.text() or run.proc.poll() is not None, DEADLINE,
             'the graph to start')
    assert run.proc.poll() is None, run.text()[-3000:]
    expected = {f'{namespace}/{name}' for name in (
        'hydraulic_plant_sim', 'trajectory_gen', 'vdc_controller', 'recorder',
        'recorder_readers')}
    def listed() -> list[str] | None:
        # Each name once. A process of an earlier test that has exited can stay listed until
        # its DDS lease runs out (its last graph update lost): wait for that, not for ever
        # (two live nodes of one name never go away).
        names = node_names()
        ours = [n for n in names if n.startswith(f'{namespace}/')]
        return names if expected <= set(names) and len(ours) == len(set(ours)) else None

    wait_for(listed, 60.0, f'ros2 node list to show {sorted(expected)}, each once')
    # A terminal's Ctrl-C goes to the whole foreground group: ros2 launch and its nodes.
    os.killpg(run.proc.pid, signal.SIGINT)
    assert run.wait() == 0, run.text()[-3000:]
    assert_nothing_survives(run)
    text = run.text()
    assert 'Publisher already registered' not in text, text[-3000:]
    assert_valid_bag(bag, text)
    if not namespace:
        # robot_state_publisher:=true is the default; without the package the graph runs on.
        missing = subprocess.run(['ros2', 'pkg', 'prefix', 'robot_state_publisher'],
                                 env=rostools.ros2_env(), capture_output=True,
                                 check=False).returncode != 0
        assert ('robot_state_publisher is not installed' in text) is missing, text[-3000:]
