"""Replay and analysis of recorded bags, over real DDS where nodes are involved."""

import json
import math
import os
import shutil
import time
import warnings
from pathlib import Path

import numpy as np
import pytest

if not os.environ.get('CI'):
    pytest.importorskip('rclpy', reason='needs ROS 2: run through make test')

from vdc_bags import bagio  # noqa: E402
from vdc_bringup import graph  # noqa: E402
from vdc_experiments import analyze  # noqa: E402
from vdc_testing import rostools  # noqa: E402

pytestmark = pytest.mark.ros
DURATION = 3.0  # two MCAP chunks (about 1 MiB each): one survives a cut


@pytest.fixture(scope='module')
def recorded(tmp_path_factory):
    tmp = tmp_path_factory.mktemp('replay')
    bag = tmp / 'original'
    g = graph.start_lockstep('vdc_bsi', DURATION, tmp / 'logs', bag)
    try:
        assert g.wait('plant', timeout=120.0) == 0, g.tail('plant')
    finally:
        g.stop()
    return bag


def replay_into_recorder(tmp: Path, bag: Path, params: dict, extra: dict | None = None
                         ) -> tuple[Path, graph.Graph]:
    out = tmp / 'replayed'
    g = graph.Graph()
    g.start('recorder', graph.node_command('recorder', {'output': str(out)}), tmp / 'logs')
    for name, cmd in (extra or {}).items():
        g.start(name, cmd, tmp / 'logs')
    g.start('replay', graph.node_command('replay', {'bag': str(bag), **params}), tmp / 'logs')
    return out, g


#: Replay speed of the test of every message: the six 1 kHz topics then make 1500 msg/s,
#: within the recorder's lossless throughput on a host 3.8x slower than the one where
#: bench_recorder measures about 8000 msg/s.
RATE = 0.25


def test_replay_publishes_every_message_once_in_order_with_scaled_timing(recorded, tmp_path):
    out, g = replay_into_recorder(tmp_path, recorded, {'rate': RATE,
                                                       'wait_for_subscribers': 1})
    try:
        assert g.wait('replay', timeout=120.0) == 0, g.tail('replay')
    finally:
        g.stop()
    original = bagio.raw_messages(recorded)
    replayed = bagio.raw_messages(out)
    # /diagnostics of the replayed bag mixes the replayed reports with the new recorder's own.
    assert len(original.pop('/diagnostics')) > 0
    replayed.pop('/diagnostics')
    assert original.keys() == replayed.keys()
    for topic in original:
        assert replayed[topic] == original[topic], topic  # each once, in order, unchanged
    # Timing: the replayed gaps are the recorded ones divided by the rate.
    t_orig = np.array([t for t, _ in bagio.topic_messages(recorded, 'encoder')], float)
    t_rep = np.array([t for t, _ in bagio.topic_messages(out, 'encoder')], float)
    span_orig = (t_orig[-1] - t_orig[0]) * 1e-9
    span_rep = (t_rep[-1] - t_rep[0]) * 1e-9
    assert span_rep == pytest.approx(span_orig / RATE, rel=0.05, abs=0.02)


def test_open_loop_rerun_reproduces_the_recorded_commands(recorded, tmp_path):
    controller = graph.node_command('controller', {'law': 'vdc_bsi'}, use_sim_time=True)
    out, g = replay_into_recorder(
        tmp_path, recorded,
        # run_start has no stamp: it goes out before tick 0, outside the paced ticks.
        {'topics': ['/clock', '/encoder', '/pressures', '/reference', '/run_start'],
         'pace_topic': 'valve_command', 'wait_for_subscribers': 2},
        extra={'controller': controller})
    try:
        assert g.wait('replay', timeout=120.0) == 0, g.tail('replay')
    finally:
        g.stop()
    original = bagio.raw_messages(recorded)
    rerun = bagio.raw_messages(out)
    assert len(original['/valve_command']) == int(DURATION / 1e-3)
    assert rerun['/valve_command'] == original['/valve_command']
    assert rerun['/controller_status'] == original['/controller_status']
    assert rerun['/run_start'] == original['/run_start']


def test_bags_are_readable_by_mcap_ros2(recorded):
    with warnings.catch_warnings():  # the module warns that it is deprecated
        warnings.simplefilter('ignore', DeprecationWarning)
        from mcap_ros2.reader import read_ros2_messages

    mcap_file = next(recorded.glob('*.mcap'))
    counts: dict[str, int] = {}
    angles = []
    for m in read_ros2_messages(str(mcap_file)):
        counts[m.channel.topic] = counts.get(m.channel.topic, 0) + 1
        if m.channel.topic == '/encoder':
            angles.append(m.ros_msg.angle)
    assert counts == bagio.topic_counts(recorded)
    rosbags_angles = [msg.angle for _, msg in bagio.topic_messages(recorded, 'encoder')]
    assert angles == rosbags_angles


def test_analysis_round_trip_of_a_real_bag(recorded, tmp_path):
    summary = analyze.analyze([recorded], tmp_path / 'report', quiet=True,
                              steady_window=1.0)
    entry = summary['original']
    log = bagio.read_run(recorded)
    assert entry['ticks'] == int(DURATION / 1e-3)
    assert entry['max_abs_error_deg'] == pytest.approx(
        float(np.max(np.abs(np.degrees(log['error'])))))
    assert entry['peak_pressure_a_bar'] == pytest.approx(np.max(log['p_a']) / 1e5)
    assert entry['period_s']['p50'] == pytest.approx(1e-3)  # lock-step: simulated period
    assert len(entry['theta_b_convergence_s']) == 3
    data = json.loads((tmp_path / 'report' / 'summary.json').read_text())
    assert data['original']['ticks'] == entry['ticks']
    assert (tmp_path / 'report' / 'fig_original.png').stat().st_size > 10_000
    assert 'fig_error_comparison.png' in (tmp_path / 'report' / 'report.md').read_text()


def test_analysis_of_a_bag_without_metadata(recorded, tmp_path):
    broken = tmp_path / 'killed'
    shutil.copytree(recorded, broken)
    (broken / 'metadata.yaml').unlink()
    # Cut the MCAP inside its last chunk, as a recorder killed mid-write would leave it:
    # everything up to the last complete chunk must come back.
    mcap_file = next(broken.glob('*.mcap'))
    data = mcap_file.read_bytes()
    mcap_file.write_bytes(data[: len(data) * 3 // 4])
    log = bagio.read_run(broken)
    full = bagio.read_run(recorded)
    n = len(log['t'])
    assert 0 < n < len(full['t'])
    np.testing.assert_array_equal(log['u'][: n - 1], full['u'][: n - 1])
    assert math.isfinite(analyze.run_metrics(log, 0.5)['mu_s'])


def test_start_offset_topic_filter_and_loop(recorded, tmp_path):
    out, g = replay_into_recorder(tmp_path, recorded, {
        'topics': ['/encoder'], 'start_offset': 2.0, 'loop': True, 'rate': 1.0,
        'wait_for_subscribers': 1})
    try:
        # Two passes over the last second, and the start of a third: the log says when
        # each pass ends, whatever the host's speed.
        assert g.wait_for_log('replay', 'pass 2 complete', timeout=120.0), g.tail('replay')
        assert g.processes['replay'].poll() is None  # looping: still running
    finally:
        g.stop()
    counts = bagio.topic_counts(out)
    # Only the selected topic, plus the /clock the replay synthesises from the bag time
    # because /clock itself was filtered out (and the recorder's own /diagnostics). Topics
    # without messages are left out: the recorder also subscribes to a publisher that a
    # node of an earlier test left in discovery (e.g. the plant's latched run_start).
    assert {topic for topic, n in counts.items() if n} == {'/encoder', '/clock', '/diagnostics'}
    stamps = [bagio.stamp_ns(m) for _, m in bagio.topic_messages(out, 'encoder')]
    assert min(stamps) >= 2_000_000_000 - 20_000_000  # nothing before the offset
    # A pass ends where the stamps jump back. (It holds 1000 or 1001 messages: the offset
    # applies to the bag's log time, which lags a stamp by 0 or 1 tick.)
    n = next((i for i in range(1, len(stamps)) if stamps[i] < stamps[i - 1]), None)
    assert n is not None and 990 <= n <= 1010, n  # more than one pass: it looped
    first_pass = stamps[:n]
    assert stamps[n:2 * n] == first_pass[: len(stamps[n:2 * n])]


def test_replay_starts_at_once_by_default_as_ros2_bag_play(recorded, tmp_path):
    """Nobody listening, default parameters: it plays and ends."""
    g = graph.Graph()
    g.start('replay', graph.node_command('replay', {'bag': str(recorded), 'rate': 0.0}),
            tmp_path)
    try:
        assert g.wait('replay', timeout=60.0) == 0, g.tail('replay')
    finally:
        g.stop()
    log = g.logs['replay'].read_text()
    assert 'replay started' in log and 'replay complete' in log, log
    assert 'waiting' not in log, log


def test_replay_that_waits_for_subscribers_says_for_which(recorded, tmp_path):
    """wait_for_subscribers:=1, nobody listening: one line names them, nothing plays."""
    g = graph.Graph()
    g.start('replay', graph.node_command('replay', {
        'bag': str(recorded), 'wait_for_subscribers': 1, 'topics': ['/encoder', '/pressures']}),
        tmp_path)
    try:
        g.wait_for_log('replay', 'waiting for')
        time.sleep(1.0)
        assert g.processes['replay'].poll() is None  # still waiting, not playing to nobody
    finally:
        g.stop()
    log = g.logs['replay'].read_text()
    lines = [line for line in log.splitlines() if 'waiting for subscribers' in line]
    assert lines, log
    assert '/encoder (0/1)' in lines[0] and '/pressures (0/1)' in lines[0], lines[0]
    assert 'replay started' not in log, log


def start_hz(g: graph.Graph, log_dir: Path) -> None:
    """What a user types in a second terminal: the real ``ros2 topic hz /encoder``."""
    rostools.require_tools()
    g.start('hz', ['ros2', 'topic', 'hz', '/encoder'], log_dir, env=rostools.ros2_env())


def test_a_lone_ros2_topic_hz_gets_its_topic_while_the_other_waits(recorded, tmp_path):
    """Two topics, wait_for_subscribers:=1, one listener: its topic flows, the other waits."""
    g = graph.Graph()
    g.start('replay', graph.node_command('replay', {
        'bag': str(recorded), 'wait_for_subscribers': 1, 'loop': True,
        'topics': ['/encoder', '/pressures']}), tmp_path)
    try:
        assert g.wait_for_log('replay', 'waiting for subscribers', timeout=120.0), \
            g.tail('replay')
        start_hz(g, tmp_path)
        assert g.wait_for_log('hz', 'average rate', timeout=120.0), (
            g.tail('hz'), g.tail('replay'))
        log = g.logs['replay'].read_text()
        assert 'replay started; /pressures wait for subscribers' in log, log
    finally:
        g.stop()
    log = g.logs['replay'].read_text()
    waits = [line for line in log.splitlines() if 'waiting for subscribers' in line]
    assert '/encoder (0/1)' in waits[0] and '/pressures (0/1)' in waits[0], waits
    # Once /encoder flows, the lines name only the topic still waiting.
    started = log.index('replay started')
    later = [line for line in log[started:].splitlines() if 'waiting for subscribers' in line]
    assert all('/encoder' not in line and '/pressures (0/1)' in line for line in later), later


def test_a_topic_that_gets_its_subscriber_later_joins_the_replay(recorded, tmp_path):
    """The waiting topic flows from the bag time reached once its subscriber comes."""
    out = tmp_path / 'late'
    g = graph.Graph()
    g.start('replay', graph.node_command('replay', {
        'bag': str(recorded), 'wait_for_subscribers': 1, 'rate': RATE,
        'topics': ['/encoder', '/pressures']}), tmp_path)
    try:
        assert g.wait_for_log('replay', 'waiting for subscribers', timeout=120.0)
        start_hz(g, tmp_path)
        assert g.wait_for_log('replay', 'replay started', timeout=120.0), g.tail('replay')
        # A recorder of /pressures alone comes later: the topic then joins.
        g.start('recorder', graph.node_command('recorder', {
            'output': str(out), 'include': '^/pressures$'}), tmp_path)
        assert g.wait('replay', timeout=180.0) == 0, g.tail('replay')
    finally:
        g.stop()
    log = g.logs['replay'].read_text()
    assert '/pressures: 1 subscriber(s), playing it from here' in log, log
    skipped = int(log.split('playing it from here (')[1].split(' ')[0])
    replayed = [bagio.stamp_ns(m) for _, m in bagio.topic_messages(out, 'pressures')]
    original = [bagio.stamp_ns(m) for _, m in bagio.topic_messages(recorded, 'pressures')]
    # What was sent is the tail of the bag, from where the subscriber came, in order.
    assert 0 < len(replayed) and replayed == original[len(original) - len(replayed):]
    assert len(replayed) + skipped == len(original), (len(replayed), skipped)
    assert f'/pressures {skipped}' in log.split('replay complete')[1], log


def test_a_stop_during_the_bag_load_ends_it(recorded):
    """Ctrl-C while a long bag loads: the load asks every STOP_CHECK messages and ends."""
    from rclpy.executors import ExternalShutdownException

    from vdc_bags.replay_node import STOP_CHECK, ReplayNode

    asked: list[int] = []

    def stopped() -> bool:
        asked.append(1)
        return len(asked) == 2

    whole, _ = ReplayNode.load(recorded, set(), 0.0, False)
    assert len(whole) > 2 * STOP_CHECK  # the stop comes at the second check, mid-load
    with pytest.raises(ExternalShutdownException, match='stopped while loading'):
        ReplayNode.load(recorded, set(), 0.0, False, stopped=stopped)
    assert len(asked) == 2
