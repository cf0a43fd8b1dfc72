"""The start of a bridge run over real processes, UDP and DDS: when the target's silence counts.

A healthy lock-step run (bridge, target emulator, controller, trajectory: ``graph.start_bridge``)
logs no ERROR and no lost link, from the first sample to the end; a graph whose target never
sends still reports the missing target once the graph is ready (the real-time case, the bridge
alone in front of nothing, is ``test_bridge.py``'s
``test_no_samples_is_an_error_and_flowing_is_said_only_once_they_flow``).
"""

import os

import pytest

if not os.environ.get('CI'):
    pytest.importorskip('rclpy', reason='needs ROS 2: run through make test')

from vdc_bringup import graph  # noqa: E402
from vdc_testing.ports import session_pair  # noqa: E402

pytestmark = pytest.mark.ros


def test_healthy_lockstep_emulator_run_logs_no_error_and_no_lost_link(tmp_path):
    duration = 2.0  # simulated [s]
    g = graph.start_bridge('vdc_bsi', duration, tmp_path / 'logs', None,
                           ports=session_pair(116))
    try:
        assert g.wait('emulator', timeout=180.0) == 0, g.tail('emulator')
    finally:
        codes = g.stop()
    assert all(c == 0 for c in codes.values()), codes
    emulator = g.logs['emulator'].read_text(errors='replace')
    assert 'done: 2000 periods' in emulator, emulator[-2000:]
    bridge = g.logs['bridge'].read_text(errors='replace')
    assert 'graph ready' in bridge and 'samples flowing from the target' in bridge, bridge
    for word in ('[ERROR]', 'no samples from the target', 'link lost', 'flowing again'):
        assert word not in bridge, (word, bridge[-4000:])
    for name, path in g.logs.items():
        text = path.read_text(errors='replace')
        assert '[ERROR]' not in text, (name, text[-3000:])


def test_lockstep_target_that_never_sends_is_an_error_once_the_graph_is_ready(tmp_path):
    bridge_port, target_port = session_pair(118)  # nothing listens on or sends from it
    logs = tmp_path / 'logs'
    required = graph.required_subscribers(False)
    g = graph.Graph()
    try:
        g.start('controller', graph.node_command(
            'controller', {'law': 'vdc_bsi', 'mode': 'lockstep'}, use_sim_time=True), logs)
        g.start('trajectory', graph.node_command(
            'trajectory', {'mode': 'lockstep', 'duration': 2.0,
                           'required_subscribers': required}, use_sim_time=True), logs)
        g.start('bridge', graph.node_command('bridge', {
            'mode': 'lockstep', 'local_port': bridge_port, 'target_port': target_port,
            'required_subscribers': required}), logs)
        assert g.wait_for_log('bridge', 'graph ready', timeout=120.0), g.tail('bridge')
        assert g.wait_for_log('bridge', 'no samples from the target', timeout=30.0), (
            g.tail('bridge'))
    finally:
        codes = g.stop()
    assert all(c == 0 for c in codes.values()), codes
    bridge = g.logs['bridge'].read_text(errors='replace')
    lines = bridge.splitlines()
    ready = next(i for i, line in enumerate(lines) if 'graph ready' in line)
    errors = [i for i, line in enumerate(lines) if '[ERROR]' in line]
    assert errors and errors[0] > ready, bridge  # not before samples were expected
    error = lines[errors[0]]
    assert 'no samples from the target: none received on UDP port' in error, error
    assert 'since the graph was ready' in error, error
