"""Ctrl-C twice, as a terminal sends it to the whole graph: every node ends cleanly (issue 13).

A terminal's Ctrl-C goes to every process of the foreground process group, and ``ros2
launch`` forwards one more; pressed twice, each node gets a second SIGINT while it is
shutting down. Each graph here runs in a process group of its own (``graph.Graph``'s
``group``), gets SIGINT twice 50 ms apart, and must then: exit 0 on every process, log no
traceback, and leave a finalised bag (metadata.yaml, an MCAP with its summary and footer)
whose message counts match ``recording_report.yaml``.

Needs the built workspace and the ROS environment (``make test`` provides both).
"""

import os
import signal
import subprocess
import time
from pathlib import Path

import numpy as np
import pytest
import yaml

if not os.environ.get('CI'):
    pytest.importorskip('rclpy', reason='needs ROS 2: run through make test')

from rosbags.highlevel import AnyReader  # noqa: E402

from vdc_bags import bagio  # noqa: E402
from vdc_bringup import graph  # noqa: E402
from vdc_testing.ports import session_pair  # noqa: E402

pytestmark = pytest.mark.ros
MCAP_MAGIC = b'\x89MCAP0\r\n'
#: What a clean shutdown never prints (issue 12's shutdown noise included).
NOISE = ('Traceback', 'KeyboardInterrupt', 'never awaited', 'Exception ignored')
GAP = 0.05  # between the two SIGINTs [s]
EXIT_TIMEOUT = 30.0
REALTIME_TOPICS = ('/encoder', '/reference', '/valve_command', '/controller_status')
LOCKSTEP_TOPICS = ('/clock', *REALTIME_TOPICS)


def wait_for_messages(g: graph.Graph, bag: Path, topics: tuple[str, ...],
                      timeout: float = 90.0) -> None:
    """Wait until the recorder has flushed messages of every topic in ``topics`` to disk.

    The recorder closes its MCAP chunk every ``flush_period``; the bag without its
    metadata.yaml is read up to the last complete record (``bagio``).
    """
    deadline = time.monotonic() + timeout
    counts: dict[str, int] = {}
    while time.monotonic() < deadline:
        for proc_name, proc in g.processes.items():
            assert proc.poll() is None, (proc_name, proc.returncode, g.tail(proc_name, 40))
        files = sorted(bag.glob('*.mcap'))
        if files:
            counts = bagio.topic_counts(files[0])
            if all(counts.get(topic, 0) > 0 for topic in topics):
                return
        time.sleep(0.25)
    raise AssertionError(f'the recorder did not record {topics} within {timeout:g} s: '
                         f'{counts}\n' + g.tail('recorder', 40))


def interrupt_twice(g: graph.Graph) -> dict[str, int | None]:
    """SIGINT to the graph's process group twice, ``GAP`` apart; the exit codes.

    ``None`` for a process still running after ``EXIT_TIMEOUT``.
    """
    g.signal_group(signal.SIGINT)
    time.sleep(GAP)
    g.signal_group(signal.SIGINT)
    codes: dict[str, int | None] = {}
    deadline = time.monotonic() + EXIT_TIMEOUT
    for name, proc in g.processes.items():
        try:
            codes[name] = proc.wait(timeout=max(0.1, deadline - time.monotonic()))
        except subprocess.TimeoutExpired:
            codes[name] = None
    return codes


def assert_clean_exit(g: graph.Graph, codes: dict[str, int | None]) -> None:
    """Every process exited 0 and printed nothing of ``NOISE``."""
    assert all(code == 0 for code in codes.values()), (codes, {
        name: g.tail(name, 60) for name, code in codes.items() if code != 0})
    for name, path in g.logs.items():
        log = path.read_text(errors='replace')
        for word in NOISE:
            assert word not in log, (name, word, log[-4000:])


def mcap_summary_counts(bag: Path) -> dict[str, int]:
    """Messages per topic from the MCAP summary (needs the footer and summary section)."""
    from mcap.reader import make_reader

    files = sorted(bag.glob('*.mcap'))
    assert len(files) == 1, files
    with files[0].open('rb') as stream:
        stream.seek(-len(MCAP_MAGIC), os.SEEK_END)
        assert stream.read() == MCAP_MAGIC, 'MCAP ends without its footer magic'
        stream.seek(0)
        summary = make_reader(stream).get_summary()
    assert summary is not None and summary.statistics is not None, 'MCAP has no summary'
    return {summary.channels[cid].topic: n
            for cid, n in summary.statistics.channel_message_counts.items()}


def assert_bag_finalised(bag: Path, topics: tuple[str, ...]) -> None:
    """metadata.yaml, a complete MCAP, and the same counts everywhere as in the report."""
    assert (bag / 'metadata.yaml').exists(), sorted(p.name for p in bag.iterdir())
    report = yaml.safe_load((bag / 'recording_report.yaml').read_text())
    assert report['failed'] is None, report
    written = {topic: entry['written'] for topic, entry in report['topics'].items()}
    for topic in topics:
        assert written.get(topic, 0) > 0, (topic, written)
    with AnyReader([bag]) as reader:
        read: dict[str, int] = {}
        for conn, _, _ in reader.messages():
            read[conn.topic] = read.get(conn.topic, 0) + 1
    nonzero = {topic: n for topic, n in written.items() if n}
    assert read == nonzero, (read, written)
    assert {t: n for t, n in bagio.topic_counts(bag).items() if n} == nonzero
    assert {t: n for t, n in mcap_summary_counts(bag).items() if n} == nonzero


def test_lock_step_graph_survives_a_double_ctrl_c(tmp_path):
    bag = tmp_path / 'bag'
    g = graph.start_lockstep('vdc_adaptive', 60.0, tmp_path / 'logs', bag, group=True)
    try:
        wait_for_messages(g, bag, LOCKSTEP_TOPICS)
        time.sleep(1.0)
        codes = interrupt_twice(g)
    finally:
        g.stop()
    assert_clean_exit(g, codes)
    assert_bag_finalised(bag, LOCKSTEP_TOPICS)


def test_real_time_graph_survives_a_double_ctrl_c(tmp_path):
    bag = tmp_path / 'bag'
    g = graph.start_realtime('vdc', 60.0, tmp_path / 'logs', bag, group=True)
    try:
        wait_for_messages(g, bag, REALTIME_TOPICS)
        time.sleep(1.0)
        codes = interrupt_twice(g)
    finally:
        g.stop()
    assert_clean_exit(g, codes)
    assert_bag_finalised(bag, REALTIME_TOPICS)


def test_bridge_and_emulator_graph_survives_a_double_ctrl_c(tmp_path):
    bag = tmp_path / 'bag'
    g = graph.start_bridge('vdc', 60.0, tmp_path / 'logs', bag, ports=session_pair(114),
                           group=True)
    try:
        wait_for_messages(g, bag, LOCKSTEP_TOPICS)
        time.sleep(1.0)
        codes = interrupt_twice(g)
    finally:
        g.stop()
    assert 'emulator' in codes
    assert_clean_exit(g, codes)
    assert_bag_finalised(bag, LOCKSTEP_TOPICS)


def test_replay_into_a_recorder_survives_a_double_ctrl_c(tmp_path):
    # A short lock-step bag, then replayed at half speed into a second recorder and
    # interrupted mid-replay: replay and recorder both end cleanly.
    original = tmp_path / 'original'
    g = graph.start_lockstep('vdc_bsi', 3.0, tmp_path / 'logs_original', original)
    try:
        assert g.wait('plant', timeout=graph.RUN_TIMEOUT) == 0, g.tail('plant')
    finally:
        g.stop()
    replayed = tmp_path / 'replayed'
    logs = tmp_path / 'logs'
    g = graph.Graph(group=True)
    g.start('recorder', graph.node_command('recorder', {'output': str(replayed)}), logs)
    g.start('replay', graph.node_command('replay', {'bag': str(original), 'rate': 0.5}), logs)
    try:
        wait_for_messages(g, replayed, LOCKSTEP_TOPICS)
        time.sleep(1.0)
        codes = interrupt_twice(g)
    finally:
        g.stop()
    assert_clean_exit(g, codes)
    assert_bag_finalised(replayed, LOCKSTEP_TOPICS)



STUCK_NODE = """
import ctypes
from rclpy.node import Node
from vdc_ros_common.node_main import run_node


class Stuck(Node):
    NAME = 'stuck'

    def __init__(self):
        super().__init__(self.NAME)
        self.create_timer(0.1, lambda: print('spinning', flush=True))

    def destroy_node(self):
        ctypes.PyDLL(None).sleep(60)  # the rclpy hang: native, holding the GIL


raise SystemExit(run_node(Stuck, []))
"""


def test_a_teardown_that_blocks_holding_the_gil_still_ends_with_the_nodes_code():
    """run_node's exit_watchdog: a destroy_node() that never returns (issue 13's CI hang)."""
    import sys

    from vdc_ros_common.node_main import TEARDOWN_TIMEOUT

    proc = subprocess.Popen([sys.executable, '-c', STUCK_NODE], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True)
    try:
        assert proc.stdout is not None
        assert proc.stdout.readline().strip() == 'spinning'
        proc.send_signal(signal.SIGINT)
        begin = time.monotonic()
        code = proc.wait(timeout=TEARDOWN_TIMEOUT + 20.0)
        elapsed = time.monotonic() - begin
    finally:
        proc.kill()
    stderr = proc.stderr.read() if proc.stderr else ''
    assert code == 0, stderr
    assert TEARDOWN_TIMEOUT - 0.5 <= elapsed, elapsed  # not before the teardown's time
    assert '[WARN] [stuck]: rclpy teardown still blocked 5 s after the node closed' in stderr


def caught_signals(pid: int) -> int:
    """The signals the process has a handler for (``SigCgt`` of /proc/<pid>/status)."""
    for line in Path(f'/proc/{pid}/status').read_text().splitlines():
        if line.startswith('SigCgt:'):
            return int(line.split()[1], 16)
    return 0


def wait_for_the_import_hold(proc: subprocess.Popen[bytes], timeout: float = 30.0) -> None:
    """Wait until ``vdc_ros_common.entry`` holds SIGTERM (Python itself never catches it).

    Before that moment the interpreter is still starting (its site module, the ROS wheels'
    bootstrap): a signal there ends the process the interpreter's way, outside the suite.
    """
    deadline = time.monotonic() + timeout
    while not caught_signals(proc.pid) & (1 << (signal.SIGTERM - 1)):
        assert proc.poll() is None and time.monotonic() < deadline, proc.returncode
        time.sleep(0.001)


@pytest.mark.parametrize('node, params', [
    ('plant', {'mode': 'lockstep',
               'sim.required_subscribers': graph.required_subscribers(False)}),
    ('controller', {'mode': 'lockstep', 'law': 'vdc'}),
])
def test_a_ctrl_c_anywhere_in_a_nodes_start_is_a_clean_stop(tmp_path, node, params):
    """The CI failure of stop 21: SIGINT in rclpy's C-extension init gave exit 1.

    SIGINT at 30 ms steps from the moment the executable's import hold is in place through
    its first second and a half (imports: rclpy, numba; the node built; its spin): exit 0
    and no traceback each time.
    """
    cmd = graph.node_command(node, params)
    for delay in np.arange(0.0, 1.5, 0.03):
        log = tmp_path / f'{node}_{delay:.2f}.log'
        with log.open('wb') as out:
            proc = subprocess.Popen(cmd, stdout=out, stderr=subprocess.STDOUT)
            try:
                wait_for_the_import_hold(proc)
                time.sleep(delay)
                proc.send_signal(signal.SIGINT)
                code = proc.wait(timeout=EXIT_TIMEOUT)
            finally:
                proc.kill()
                proc.wait()
        text = log.read_text(errors='replace')
        assert code == 0 and not any(word in text for word in NOISE), (delay, code, text)
