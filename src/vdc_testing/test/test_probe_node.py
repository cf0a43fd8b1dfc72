"""The probe's received messages carry the middleware's own times (real DDS, one process).

A controller's reaction is judged by when its answer was published, not by when the
probe's Python callback got to it: ``Received.published`` and ``Received.lag`` must be the
middleware's times, consistent with the system clock around the exchange.
"""

import os
import time

import pytest

if not os.environ.get('CI'):
    pytest.importorskip('rclpy', reason='needs ROS 2: run through make test')

from vdc_testing.probe_node import Probe, Received  # noqa: E402

pytestmark = pytest.mark.ros


def test_a_received_message_has_its_publish_time_and_the_probes_callback_lag():
    probe = Probe(watch=('encoder',))
    try:
        probe.wait_for_subscribers('encoder', count=0)
        rx = probe.rx['encoder']
        hit, k = None, 0
        deadline = time.monotonic() + 10.0
        while hit is None and time.monotonic() < deadline:  # until discovery has matched
            k += 1
            before = time.time()
            probe.publish('encoder', counts=k, angle=0.25)
            hit = rx.first(time.monotonic() - 1.0, lambda m, k=k: m.counts == k, 0.2)
        after = time.time()
        assert hit is not None
        msg = hit[1]
        published, lag = rx.published(msg), rx.lag(msg)
        assert published is not None and lag is not None
        assert before <= published <= after
        assert 0.0 <= lag <= after - before
    finally:
        probe.close()


def test_a_message_stored_without_message_info_has_no_middleware_times():
    rx = Received()
    rx.add('sample')
    rx.add_with_info('unstamped', {'source_timestamp': 0, 'received_timestamp': 0})
    assert [m for _, m in rx.since(0.0)] == ['sample', 'unstamped']
    assert rx.published('sample') is None and rx.lag('sample') is None
    assert rx.published('unstamped') is None
