"""The controller node as a process over real DDS: the real-time join of a sample's messages.

DDS orders nothing across two topics. When a sample's encoder message reaches a real-time
controller before any pressures (the pressures reader matched its writer late, and the
sample came again on the writer's heartbeat), the law must still run on that sample once
its pressures come: the plant's first sample was left unanswered that way in a clean CI
run (the law ran from the second sample on).
"""

import os
import time

import pytest

if not os.environ.get('CI'):
    pytest.importorskip('rclpy', reason='needs ROS 2: run through make test')

from vdc_bringup import graph  # noqa: E402
from vdc_common.modes import Mode  # noqa: E402
from vdc_testing.probe_node import Probe  # noqa: E402

pytestmark = pytest.mark.ros

ANGLE, SUPPLY, P_A, P_B = 0.1, 100e5, 45e5, 35e5  # [rad], [Pa]: a rig at rest
GAP = 0.3  # [s] encoder -> its pressures; below the stale timeout the test sets


def test_an_encoder_before_any_pressures_is_answered_when_its_own_pressures_come(tmp_path):
    probe = Probe(watch=('valve_command', 'controller_status'))
    g = graph.Graph()
    try:
        g.start('controller', graph.node_command(
            'controller', {'law': 'pid', 'mode': Mode.REALTIME,
                           'supervisor.stale_timeout': 1.0}), tmp_path / 'logs')
        for topic in ('encoder', 'pressures', 'reference'):
            probe.wait_for_subscribers(topic)
        probe.publish('reference', angle=ANGLE + 0.01, velocity=0.0, acceleration=0.0)
        time.sleep(GAP)
        t0 = time.monotonic()
        first = probe.publish('encoder', counts=0, angle=ANGLE)
        time.sleep(GAP)
        assert not [m for _, m in probe.rx['valve_command'].since(t0)
                    if m.header.stamp == first.header.stamp]  # it waits for its pressures
        probe.publish('pressures', first.header.stamp, supply=SUPPLY, chamber_a=P_A,
                      chamber_b=P_B)
        answer = probe.rx['controller_status'].first(
            t0, lambda m: m.header.stamp == first.header.stamp, 3.0)
        assert answer is not None, g.tail('controller')
        status = answer[1]
        assert not status.law_held and status.faults == 0
        assert status.measured_angle == ANGLE and status.command != 0.0  # the law ran on it
        # Its latency is from the encoder's receipt: the wait for the pressures is in it.
        assert status.latency >= GAP * 0.9
        assert 'the first sample waited' in g.logs['controller'].read_text()
        # A later sample whose pressures come first (the plant's order) is answered at once.
        later = probe.publish('pressures', supply=SUPPLY, chamber_a=P_A, chamber_b=P_B)
        time.sleep(0.05)
        t1 = time.monotonic()
        probe.publish('encoder', later.header.stamp, counts=0, angle=ANGLE)
        assert probe.rx['valve_command'].first(
            t1, lambda m: m.header.stamp == later.header.stamp, 3.0) is not None
    finally:
        g.stop()
        probe.close()
