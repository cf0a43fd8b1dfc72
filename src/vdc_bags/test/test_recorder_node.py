"""The recorder node as a real process over real DDS: what it subscribes to, and with what QoS."""

import os
import time

import pytest

if not os.environ.get('CI'):
    pytest.importorskip('rclpy', reason='needs ROS 2: run through make test')

from vdc_bags import bagio  # noqa: E402
from vdc_bringup import graph  # noqa: E402

pytestmark = pytest.mark.ros


def test_a_topic_seen_first_through_a_subscription_is_recorded_with_its_publishers_qos(
        tmp_path):
    """A best-effort publisher that appears after a reliable subscriber is still recorded.

    The recorder used to subscribe as soon as the topic showed up in the graph, here through
    a subscription, with no publisher to take the QoS from; its reliable subscription then
    never matched the best-effort publisher, and the bag had none of its messages.
    """
    import rclpy
    from rclpy.qos import QoSProfile, ReliabilityPolicy
    from std_msgs.msg import Int64

    from vdc_ros_common.lean_executor import LeanExecutor

    bag = tmp_path / 'bag'
    g = graph.Graph()
    g.start('recorder', graph.node_command('recorder', {'output': str(bag)}), tmp_path / 'logs')
    context = rclpy.Context()
    rclpy.init(context=context)
    node = rclpy.create_node('qos_order_probe', context=context)
    executor = LeanExecutor(context=context)
    executor.add_node(node)
    try:
        node.create_subscription(Int64, 'qos_order', lambda m: None,
                                 QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE))
        deadline = time.monotonic() + 30.0
        while 'recording /diagnostics' not in g.logs['recorder'].read_text():  # its own
            assert time.monotonic() < deadline, g.tail('recorder')
            executor.spin_once(timeout_sec=0.05)
        end = time.monotonic() + 1.0  # several discovery polls with the subscriber alone
        while time.monotonic() < end:
            executor.spin_once(timeout_sec=0.05)
        pub = node.create_publisher(
            Int64, 'qos_order', QoSProfile(depth=10, reliability=ReliabilityPolicy.BEST_EFFORT))
        deadline = time.monotonic() + 30.0
        # Our reliable subscription never matches it (it only made the topic visible first):
        # the one subscription that can is the recorder's, if it follows the publisher.
        while pub.get_subscription_count() < 1:
            assert time.monotonic() < deadline, 'the recorder never matched: ' + g.tail(
                'recorder')
            executor.spin_once(timeout_sec=0.05)
        for i in range(20):
            pub.publish(Int64(data=i))
            executor.spin_once(timeout_sec=0.01)
        time.sleep(0.5)
    finally:
        executor.shutdown()
        node.destroy_node()
        rclpy.try_shutdown(context=context)
        g.stop()
    assert [m.data for _, m in bagio.topic_messages(bag, '/qos_order')] == list(range(20))
