"""Every ``ros2`` command the README and the docs print, run with the real tools.

``printed_commands`` collects them: each line of a fenced code block that runs ``ros2``
(with a ``\\`` continuation joined, ``VAR=value`` prefixes kept), and each inline code span
of four words or more that starts with ``ros2``. Each one is either run by a scenario below
(``SCENARIOS`` names the commands each one runs, as printed) or listed in ``NOT_HERE`` with
why it cannot run on one machine without a rig; ``MENTIONS`` are inline names of a tool or
an executable, not commands. A command added to the docs fails
``test_every_printed_command_is_run_here`` until a scenario runs it.

A command runs as a user's shell runs it (``bash -c``, so ``~`` and ``$PYTHONPATH`` expand),
from a folder with the project's ``config/`` and ``src/``, in the real tools' environment
(``vdc_testing.rostools``). Two changes to what is printed, the same for every scenario: a
placeholder is filled in (``bags/<run>/vdc_bsi`` is a bag a scenario recorded,
``/tmp/vdc_bsi_tf`` a folder of the test's), and a run of 120 simulated seconds is
shortened by a later ``duration`` value (the later of two values wins, in rcl and in launch
alike). Each scenario then checks what the docs say the command does.
"""

from __future__ import annotations

import os
import re
import shutil
import signal
import subprocess
import time
from collections.abc import Callable, Iterator
from dataclasses import dataclass
from pathlib import Path

import pytest

from vdc_bags import bagio
from vdc_experiments.config import REPO_ROOT
from vdc_testing import rostools

pytestmark = pytest.mark.ros

DOCS = [REPO_ROOT / 'README.md', *sorted((REPO_ROOT / 'docs').glob('*.md')),
        *sorted(REPO_ROOT.glob('src/*/README.md')), REPO_ROOT / 'layouts' / 'README.md',
        REPO_ROOT / 'bags' / 'README.md']
#: A failure guard for a process to start or end, on a slow host [s].
DEADLINE = 600.0
#: The recorded run's length [s]: the replay's start_offset (10 s) and a second more.
RUN_S = 11.0
LAUNCH = 'ros2 launch vdc_bringup thesis_experiment.launch.py'
HAND_RUN = (
    'ros2 run vdc_bags recorder --ros-args -p output:=bags/run1 -p use_sim_time:=true',
    'ros2 run hydraulic_plant_sim plant_sim --ros-args --params-file config/plant.yaml '
    '--params-file config/common.yaml',
    'ros2 run trajectory_gen trajectory_gen --ros-args --params-file config/trajectory.yaml '
    '--params-file config/common.yaml -p use_sim_time:=true',
    'ros2 run vdc_controller vdc_controller --ros-args --params-file config/controller.yaml '
    '--params-file config/common.yaml -p law:=vdc_bsi -p use_sim_time:=true',
)
NAMESPACED_PLANT = ('ros2 run hydraulic_plant_sim plant_sim --ros-args --params-file '
                    'config/plant.yaml --params-file config/common.yaml -r __ns:=/arm1 '
                    '-r /clock:=/arm1/clock')
NAMESPACED_DIAGNOSTICS = 'ros2 topic echo /arm1/diagnostics'
DURING_THE_RUN = ('ros2 topic echo /encoder', 'ros2 param set /vdc_controller pid.kp 6.0',
                  'ros2 param set /vdc_controller pid.kp 6')
REFUSED_SET = 'ros2 param set /vdc_controller pid.kp abc'
REALTIME_LAUNCH = (f'{LAUNCH} law:=vdc_adaptive mode:=realtime duration:=5.0 '
                   'realtime:=true')
LAUNCHES = (f'{LAUNCH} law:=vdc_adaptive duration:=120', f'{LAUNCH} record:=false',
            f'{LAUNCH} loop:=composed', f'{LAUNCH} target:=emulator')
COMPOSED = ('ros2 run vdc_bringup lockstep_composed --ros-args --params-file config/plant.yaml '
            '--params-file config/trajectory.yaml --params-file config/controller.yaml '
            '--params-file config/common.yaml -p law:=vdc_bsi')
BRIDGE = ('ros2 run vdc_hardware_bridge rig_emulator --mode realtime --loss 0.01',
          'ros2 run vdc_hardware_bridge hardware_bridge --ros-args --params-file '
          'config/bridge.yaml --params-file config/common.yaml -p mode:=realtime',
          'ros2 service call /hardware_bridge/clear_fault std_srvs/srv/Trigger',
          'ros2 lifecycle get /hardware_bridge',
          'ros2 lifecycle set /hardware_bridge deactivate',
          'ros2 lifecycle set /hardware_bridge activate',
          'ros2 run vdc_controller vdc_controller --ros-args --params-file '
          'config/controller.yaml --params-file config/common.yaml --params-file '
          'config/realtime.yaml -p mode:=realtime')
BRIDGE_CONTROLLER = BRIDGE[-1]
BAG_TOOLS = ('ros2 run vdc_bags replay --ros-args -p bag:=bags/<run>/vdc_bsi -p rate:=0.5',
             'ros2 run vdc_bags bag_recover bags/<run>/vdc_bsi',
             'ros2 run vdc_bags bag_tf bags/<run>/vdc_bsi /tmp/vdc_bsi_tf')
LOOPED_REPLAY = ('ros2 run vdc_bags replay --ros-args -p bag:=bags/<run>/vdc_bsi -p rate:=0.5 '
                 '-p topics:="[\'/encoder\', \'/pressures\']" -p start_offset:=10.0 '
                 '-p loop:=true')
PLUGINS = ('PYTHONPATH=~/laws:$PYTHONPATH ros2 run vdc_controller vdc_controller --ros-args '
           '-p plugins:="[\'my_law\']" -p law:=my_law',
           'PYTHONPATH=src/vdc_controller/test/plugins:$PYTHONPATH ros2 run vdc_controller '
           'vdc_controller --ros-args -p plugins:="[\'toy_law\']" -p law:=toy_p')
SCENARIOS = {
    'test_the_nodes_by_hand_record_a_complete_run': (*HAND_RUN, *DURING_THE_RUN, REFUSED_SET),
    'test_the_real_time_launch_is_the_one_its_stop_test_runs': (REALTIME_LAUNCH,),
    'test_a_namespaced_graph_by_hand_runs_in_its_namespace': (NAMESPACED_PLANT,
                                                              NAMESPACED_DIAGNOSTICS),
    'test_the_printed_launches_end_with_their_run': LAUNCHES,
    'test_the_composed_loop_by_hand_completes_its_run': (COMPOSED,),
    'test_the_bridge_by_hand_follows_the_emulator': BRIDGE,
    'test_the_bag_tools_on_a_recorded_run': (*BAG_TOOLS, LOOPED_REPLAY),
    'test_a_plug_in_law_runs_in_the_controller': PLUGINS,
}
#: Commands that cannot run on one machine without a rig, and why.
NOT_HERE = {
    f'{LAUNCH} target:=hardware mode:=realtime': 'needs a rig (its I/O board)',
    f'{LAUNCH} target:=hardware mode:=realtime realtime:=true': 'needs a rig (its I/O board)',
    # docs/multihost.md: the controller and the rig I/O on two hosts (test_multihost.py
    # runs the same commands' nodes in two network namespaces).
    'ros2 run hydraulic_plant_sim plant_sim --ros-args --params-file config/plant.yaml '
    '--params-file config/common.yaml -p "sim.required_subscribers:=[\'encoder=2\', '
    "'pressures=2', 'valve_command=2', 'reference=2', 'controller_status=1', "
    '\'joint_states=1\', \'/clock=5\']"': 'two hosts',
    'ros2 run vdc_hardware_bridge hardware_bridge --ros-args --params-file config/bridge.yaml '
    '--params-file config/common.yaml -p mode:=realtime -p target_host:=<I/O board address>':
        'two hosts and a rig',
    'ros2 run trajectory_gen trajectory_gen --ros-args --params-file config/trajectory.yaml '
    '--params-file config/common.yaml -p use_sim_time:=true -p '
    '"required_subscribers:=[\'reference=2\']"': 'two hosts',
}
#: Inline names of an executable or a tool, not commands.
MENTIONS = {'ros2 run vdc_bringup lockstep_composed'}


def _commands(text: str) -> Iterator[str]:
    fenced, pending, prose = False, '', []
    for line in text.splitlines():
        stripped = line.strip()
        if stripped.startswith('```'):
            fenced = not fenced
            continue
        if not fenced:
            prose.append(line)
            continue
        if pending:
            pending += ' ' + stripped.removesuffix('\\').strip()
            if not stripped.endswith('\\'):
                yield pending
                pending = ''
            continue
        if re.match(r'^([A-Z_]+=\S+ )*ros2 ', stripped):
            command = re.split(r'\s{2,}#', stripped)[0].strip()
            if command.endswith('\\'):
                pending = command.removesuffix('\\').strip()
            else:
                yield command
    for span in re.findall(r'`(ros2 [^`]+)`', ' '.join(prose)):
        if len(span.split()) >= 4:
            yield span


def printed_commands() -> dict[str, list[str]]:
    """Every ``ros2`` command of the docs (whitespace normalised) and the files it is in."""
    found: dict[str, list[str]] = {}
    for path in DOCS:
        for command in _commands(path.read_text()):
            found.setdefault(' '.join(command.split()), []).append(
                str(path.relative_to(REPO_ROOT)))
    return found


def test_every_printed_command_is_run_here():
    printed = printed_commands()
    run = {c for commands in SCENARIOS.values() for c in commands}
    assert not run & set(NOT_HERE)
    missing = {c: files for c, files in printed.items()
               if c not in run and c not in NOT_HERE and c not in MENTIONS}
    assert missing == {}, 'printed in the docs, run by no test here'
    stale = (run | set(NOT_HERE) | MENTIONS) - set(printed)
    assert stale == set(), 'listed here, printed nowhere'
    assert set(SCENARIOS) <= set(globals())


@dataclass
class Shell:
    """One command run as a user's shell runs it, with its log."""

    command: str
    proc: subprocess.Popen[bytes]
    log: Path

    def text(self) -> str:
        return self.log.read_text(errors='replace')

    def wait_for(self, words: str, timeout: float = DEADLINE) -> None:
        deadline = time.monotonic() + timeout
        while words not in self.text():
            assert self.proc.poll() is None or words in self.text(), \
                f'{self.command!r} ended ({self.proc.returncode}) before {words!r}:\n' \
                f'{self.text()[-3000:]}'
            assert time.monotonic() < deadline, \
                f'{self.command!r}: no {words!r} in {timeout:g} s:\n{self.text()[-3000:]}'
            time.sleep(0.05)

    def end(self, timeout: float = DEADLINE) -> int:
        try:
            return self.proc.wait(timeout=timeout)
        except subprocess.TimeoutExpired:
            raise AssertionError(f'{self.command!r} did not end in {timeout:g} s:\n'
                                 f'{self.text()[-3000:]}') from None

    def stop(self) -> int:
        """Ctrl-C, as a terminal sends it (to the command's process group)."""
        if self.proc.poll() is None:
            os.killpg(self.proc.pid, signal.SIGINT)
        return self.end()


class Workspace:
    """A user's folder: the project's config/ and src/, a bags/ of its own."""

    def __init__(self, root: Path) -> None:
        self.root = root
        for name in ('config', 'src'):
            (root / name).symlink_to(REPO_ROOT / name)
        self.shells: list[Shell] = []
        self.env = rostools.ros2_env({'HOME': str(root)})

    def run(self, command: str, *extra: str, name: str | None = None) -> Shell:
        """Start ``command`` (as printed, placeholders filled) with ``extra`` appended."""
        text = (command.replace('bags/<run>/vdc_bsi', 'bags/run1')
                .replace('/tmp/vdc_bsi_tf', str(self.root / 'vdc_bsi_tf')))
        log = self.root / f'{name or len(self.shells)}.log'
        with log.open('wb') as out:
            proc = subprocess.Popen(['bash', '-c', ' '.join([text, *extra])], cwd=self.root,
                                    env=self.env, stdout=out, stderr=subprocess.STDOUT,
                                    start_new_session=True)
        self.shells.append(Shell(command, proc, log))
        return self.shells[-1]

    def sees_node(self, name: str) -> None:
        """Wait until the ros2 daemon's graph has node ``name``, as a user's daemon has.

        ``ros2 topic``, ``param`` and ``lifecycle`` ask the daemon (started by the first
        of them); a daemon started a moment ago has not discovered the graph yet.
        """
        deadline = time.monotonic() + DEADLINE
        while time.monotonic() < deadline:
            listed = subprocess.run(['ros2', 'node', 'list'], env=self.env, cwd=self.root,
                                    capture_output=True, text=True, check=False).stdout
            if name in listed.split():
                return
            time.sleep(0.2)
        raise AssertionError(f'the ros2 daemon did not see {name} in {DEADLINE:g} s')

    def close(self) -> None:
        for shell in self.shells:
            if shell.proc.poll() is None:
                os.killpg(shell.proc.pid, signal.SIGKILL)
                shell.proc.wait()
        # The daemon the printed commands started (it outlives them by design).
        subprocess.run(['ros2', 'daemon', 'stop'], env=self.env, cwd=self.root,
                       capture_output=True, check=False, timeout=60)


@pytest.fixture
def workspace(tmp_path: Path) -> Iterator[Workspace]:
    rostools.require_tools()
    ws = Workspace(tmp_path)
    yield ws
    ws.close()


def assert_valid_bag(bag: Path) -> dict[str, int]:
    """``mcap doctor`` passes and metadata.yaml is there; the message counts per topic."""
    [mcap] = sorted(bag.glob('*.mcap'))
    doctor = rostools.mcap_doctor(mcap)
    assert doctor.returncode == 0, doctor.stdout + doctor.stderr
    assert bagio.has_metadata(bag)
    return bagio.topic_counts(mcap)


def record_by_hand(ws: Workspace, during: Callable[[Workspace], None] | None = None
                   ) -> dict[str, int]:
    """The four ``ros2 run`` lines of docs/node_graph.md, a run of ``RUN_S``; the bag's counts.

    The plant ends the run; the others are stopped with Ctrl-C, each exiting 0.
    """
    recorder, plant, trajectory, controller = (
        ws.run(HAND_RUN[0], name='recorder'),
        ws.run(HAND_RUN[1], f'-p sim.duration:={RUN_S}', name='plant'),
        ws.run(HAND_RUN[2], name='trajectory'), ws.run(HAND_RUN[3], name='controller'))
    plant.wait_for('graph ready')
    if during is not None:
        during(ws)
    assert plant.end() == 0, plant.text()[-3000:]
    assert 'run complete' in plant.text()
    for shell in (controller, trajectory, recorder):
        assert shell.stop() == 0, shell.text()[-3000:]
    return assert_valid_bag(ws.root / 'bags' / 'run1')


def test_the_nodes_by_hand_record_a_complete_run(workspace):
    def tools_during_the_run(ws: Workspace) -> None:
        ws.sees_node('/vdc_controller')
        echo = ws.run(DURING_THE_RUN[0], name='echo')
        echo.wait_for('angle:')
        for command in DURING_THE_RUN[1:]:
            result = ws.run(command, name='param')
            assert result.end() == 0, result.text()
            assert 'Set parameter successful' in result.text(), result.text()
        refused = ws.run(REFUSED_SET, name='refused')
        refused.end()
        assert ("Setting parameter failed: parameter pid.kp = 'abc': wrong type, expected a "
                'float (an integer is taken as one), got a string') in refused.text(), \
            refused.text()
        echo.stop()

    counts = record_by_hand(workspace, tools_during_the_run)
    ticks = round(RUN_S * 1000)
    assert counts['/encoder'] == counts['/valve_command'] == ticks, counts


def test_a_namespaced_graph_by_hand_runs_in_its_namespace(workspace):
    """The plant as printed, "and the same two remaps on the trajectory, the controller and
    the recorder" (docs/node_graph.md)."""
    remaps = ('-r', '__ns:=/arm1', '-r', '/clock:=/arm1/clock')
    others = [workspace.run(command, *remaps) for command in (HAND_RUN[0], *HAND_RUN[2:])]
    plant = workspace.run(NAMESPACED_PLANT, '-p sim.duration:=5.0', name='plant')
    workspace.sees_node('/arm1/hydraulic_plant_sim')
    diagnostics = workspace.run(NAMESPACED_DIAGNOSTICS, name='diagnostics')
    diagnostics.wait_for('name: /arm1/vdc_controller')
    assert plant.end() == 0, plant.text()[-3000:]
    diagnostics.stop()
    for shell in others:
        assert shell.stop() == 0, shell.text()[-3000:]
    counts = assert_valid_bag(workspace.root / 'bags' / 'run1')
    assert counts['/arm1/encoder'] == 5000, counts
    assert not any(topic.startswith(('/encoder', '/clock')) for topic in counts), counts


@pytest.mark.parametrize('command', LAUNCHES)
def test_the_printed_launches_end_with_their_run(workspace, command):
    bag = workspace.root / 'bags' / 'launched'
    shell = workspace.run(command, 'duration:=2', f'bag:={bag}')
    assert shell.end() == 0, shell.text()[-3000:]
    if 'record:=false' in command:
        assert not bag.exists()
    else:
        counts = assert_valid_bag(bag)
        assert counts['/encoder'] == 2000, counts


def test_the_real_time_launch_is_the_one_its_stop_test_runs(tmp_path):
    """docs/benchmarks.md's real-time launch: test_realtime_stop.py runs it under the
    background load (SIGINT and SIGTERM, mcap doctor); here, that it is the same command."""
    from vdc_testing.launch_run import RealtimeLaunch

    run = RealtimeLaunch(REPO_ROOT, tmp_path)
    printed = REALTIME_LAUNCH.split()
    assert run.command()[:len(printed)] == printed, run.command()


def test_the_composed_loop_by_hand_completes_its_run(workspace):
    shell = workspace.run(COMPOSED, '-p sim.duration:=2.0 -p duration:=2.0')
    assert shell.end() == 0, shell.text()[-3000:]
    assert 'run complete: 2000 ticks' in shell.text(), shell.text()[-3000:]


def test_the_bridge_by_hand_follows_the_emulator(workspace):
    emulator = workspace.run(BRIDGE[0], name='emulator')
    bridge = workspace.run(BRIDGE[1], name='bridge')
    bridge.wait_for('samples flowing')
    controller = workspace.run(BRIDGE_CONTROLLER, name='controller')
    controller.wait_for('law vdc_bsi')
    workspace.sees_node('/hardware_bridge')
    clear = workspace.run(BRIDGE[2], name='clear_fault')
    assert clear.end() == 0, clear.text()
    assert 'response:' in clear.text() and 'success=' in clear.text(), clear.text()

    def lifecycle(index: int, words: str) -> None:
        shell = workspace.run(BRIDGE[index], name=f'lifecycle{index}')
        assert shell.end() == 0, shell.text()
        assert words in shell.text(), shell.text()

    lifecycle(3, 'active [3]')
    lifecycle(4, 'Transitioning successful')
    bridge.wait_for('inactive: valve at 0 V, output disabled')
    lifecycle(3, 'inactive [2]')
    lifecycle(5, 'Transitioning successful')
    bridge.wait_for('active: valve output enabled')
    lifecycle(3, 'active [3]')
    for shell in (controller, bridge, emulator):
        assert shell.stop() == 0, shell.text()[-3000:]
    assert 'Traceback' not in bridge.text() + controller.text()


def test_the_bag_tools_on_a_recorded_run(workspace):
    counts = record_by_hand(workspace)
    replay = workspace.run(BAG_TOOLS[0], name='replay')
    assert replay.end() == 0, replay.text()[-3000:]
    assert f'replay complete: {sum(counts.values())} messages' in replay.text(), \
        (counts, replay.text()[-3000:])
    recover = workspace.run(BAG_TOOLS[1], name='recover')
    assert recover.end() == 0, recover.text()
    assert 'bag is complete' in recover.text(), recover.text()
    tf = workspace.run(BAG_TOOLS[2], name='bag_tf')
    assert tf.end() == 0, tf.text()
    tf_counts = assert_valid_bag(workspace.root / 'vdc_bsi_tf')
    assert tf_counts['/tf'] == counts['/joint_states'], (tf_counts, counts)
    looped = workspace.run(LOOPED_REPLAY, name='looped')
    looped.wait_for('replay started')
    assert looped.stop() == 0, looped.text()[-3000:]


MY_LAW = '''"""~/laws/my_law.py: the tests' toy P law under the name of docs/architecture.md."""
from toy_law import ToyP, configure
from vdc_controller.registry import LawSpec, register

register(LawSpec('my_law', 'my law, one line', configure=configure, create=ToyP))
'''


def test_a_plug_in_law_runs_in_the_controller(workspace):
    laws = workspace.root / 'laws'
    laws.mkdir()
    (laws / 'my_law.py').write_text(MY_LAW)
    shutil.copy(REPO_ROOT / 'src/vdc_controller/test/plugins/toy_law.py', laws)
    for command, law in zip(PLUGINS, ('my_law', 'toy_p'), strict=True):
        shell = workspace.run(command, name=law)
        shell.wait_for(f'law {law}')
        assert shell.stop() == 0, shell.text()[-3000:]
