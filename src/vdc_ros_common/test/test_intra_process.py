"""Intra-process delivery (``LeanExecutor(intra_process=True)``) on real rclpy and Fast DDS.

The subscriber "elsewhere" is a node of a second rclpy context, which has a DDS participant
of its own, as a node of another process has.
"""

import os
import threading
import time
from collections.abc import Iterator

import pytest

if not os.environ.get('CI'):
    pytest.importorskip('rclpy', reason='needs ROS 2: run through make test')

import rclpy  # noqa: E402
from rclpy.context import Context  # noqa: E402
from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor  # noqa: E402
from rclpy.node import Node  # noqa: E402
from rclpy.publisher import Publisher  # noqa: E402
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy  # noqa: E402
from std_msgs.msg import Int64  # noqa: E402

from vdc_ros_common.lean_executor import LeanExecutor  # noqa: E402

pytestmark = pytest.mark.ros

TOPIC = 'ipc_numbers'


class Elsewhere:
    """A node with a DDS participant of its own (another context), spun by the test."""

    def __init__(self, context: Context) -> None:
        self.node = Node('ipc_elsewhere', context=context)
        self.executor = SingleThreadedExecutor(context=context)
        self.executor.add_node(self.node)

    def close(self) -> None:
        self.executor.shutdown(timeout_sec=0.0)
        self.node.destroy_node()


@pytest.fixture
def elsewhere(second_context) -> Iterator[Elsewhere]:
    other = Elsewhere(second_context)
    yield other
    other.close()


@pytest.fixture
def pair(context):
    """A publishing and a subscribing node in one intra-process LeanExecutor."""
    talker = Node('ipc_talker', context=context)
    listener = Node('ipc_listener', context=context)
    executor = LeanExecutor(context=context, intra_process=True)
    executor.add_node(talker)
    executor.add_node(listener)
    yield talker, listener, executor
    executor.shutdown(timeout_sec=0.0)
    listener.destroy_node()
    talker.destroy_node()


def route_of(executor: LeanExecutor, pub: Publisher):
    executor.spin_once(timeout_sec=0.0)  # the routes are made with the wait set
    return next(r for r in executor._routes if r.publisher is pub)


def test_messages_between_its_nodes_are_direct_calls_in_order(pair, spin_until):
    talker, listener, executor = pair
    pub = talker.create_publisher(Int64, TOPIC, 10)
    got: list[Int64] = []
    listener.create_subscription(Int64, TOPIC, got.append, 10)
    sent = [Int64(data=k) for k in range(300)]
    route = route_of(executor, pub)
    for msg in sent:  # a burst beyond the depth: nothing is dropped, none lags
        pub.publish(msg)
    spin_until(executor, lambda: len(got) == 300)
    assert [m.data for m in got] == list(range(300))
    assert all(a is b for a, b in zip(got, sent, strict=True))  # the object itself
    assert route.direct == 300 and not route.dds
    assert executor.local_calls == 300


def test_a_subscriber_elsewhere_puts_the_topic_on_dds_for_good(pair, elsewhere,
                                                                spin_until):
    talker, listener, executor = pair
    pub = talker.create_publisher(Int64, TOPIC, 100)
    got: list[int] = []
    listener.create_subscription(Int64, TOPIC, lambda m: got.append(m.data), 100)
    route = route_of(executor, pub)
    for k in range(50):
        pub.publish(Int64(data=k))
    spin_until(executor, lambda: len(got) == 50)
    assert route.direct == 50
    outside: list[int] = []
    sub = elsewhere.node.create_subscription(Int64, TOPIC, lambda m: outside.append(m.data),
                                             100)
    spin_until(executor, lambda: pub.get_subscription_count() == 2)
    for k in range(50, 100):
        pub.publish(Int64(data=k))
    spin_until(executor, lambda: len(got) == 100)
    spin_until(elsewhere.executor, lambda: len(outside) == 50)
    assert route.dds and route.direct == 50
    assert outside == list(range(50, 100))
    # It stays on DDS when the other subscriber leaves: each message still once, in order.
    elsewhere.node.destroy_subscription(sub)
    spin_until(executor, lambda: pub.get_subscription_count() == 1)
    for k in range(100, 110):
        pub.publish(Int64(data=k))
    spin_until(executor, lambda: len(got) == 110)
    executor.spin_once(timeout_sec=0.2)
    assert got == list(range(110)) and route.dds


def wait_matched(pub: Publisher, count: int, timeout_s: float = 10.0) -> None:
    """Until ``pub`` has ``count`` matched subscriptions, without spinning anything."""
    end = time.monotonic() + timeout_s
    while pub.get_subscription_count() != count:
        assert time.monotonic() < end, 'timed out'
        time.sleep(0.01)


def test_a_switch_with_deliveries_still_queued_keeps_each_message_in_order(pair, elsewhere,
                                                                           spin_until):
    """What is queued when the topic goes on DDS is called before a take overtakes it."""
    talker, listener, executor = pair
    executor.local_budget = 0.0  # one direct call per wakeup: the DDS take comes in between
    pub = talker.create_publisher(Int64, TOPIC, 100)
    got: list[int] = []
    listener.create_subscription(Int64, TOPIC, lambda m: got.append(m.data), 100)
    route = route_of(executor, pub)
    wait_matched(pub, 1)
    for k in range(5):
        pub.publish(Int64(data=k))
    elsewhere.node.create_subscription(Int64, TOPIC, lambda m: None, 100)
    wait_matched(pub, 2)
    for k in range(5, 10):
        pub.publish(Int64(data=k))
    assert route.dds and route.direct == 5 and executor._local.held
    spin_until(executor, lambda: len(got) == 10)
    assert got == list(range(10))
    assert not executor._local.held


def test_a_removed_node_gets_no_queued_delivery(pair):
    talker, listener, executor = pair
    pub = talker.create_publisher(Int64, TOPIC, 10)
    got: list[int] = []
    listener.create_subscription(Int64, TOPIC, lambda m: got.append(m.data), 10)
    route_of(executor, pub)
    pub.publish(Int64(data=1))
    executor.remove_node(listener)
    executor.spin_once(timeout_sec=0.05)
    assert got == [] and not executor._local


def test_a_topic_nobody_subscribes_to_is_not_written_to_dds(pair, elsewhere,
                                                             spin_until):
    talker, _, executor = pair
    pub = talker.create_publisher(Int64, 'ipc_unheard', 10)
    route = route_of(executor, pub)
    for k in range(5):
        pub.publish(Int64(data=k))
    assert route.skipped == 5
    infos: list[dict] = []
    elsewhere.node.create_subscription(Int64, 'ipc_unheard',
                                       lambda m, info: infos.append(info), 10)
    spin_until(executor, lambda: pub.get_subscription_count() == 1)
    pub.publish(Int64(data=5))
    spin_until(elsewhere.executor, lambda: len(infos) == 1)
    # The writer's first sample: the five before it never went into its history.
    assert [i['publication_sequence_number'] for i in infos] == [1]
    assert route.skipped == 5


@pytest.mark.parametrize('case', ['raw', 'with info', 'incompatible qos', 'transient local'])
def test_what_a_direct_call_cannot_serve_keeps_the_publishers_own_publish(pair, case):
    talker, listener, executor = pair
    reliable = QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE)
    pub_qos = QoSProfile(depth=10, reliability=ReliabilityPolicy.BEST_EFFORT) if (
        case == 'incompatible qos') else QoSProfile(
            depth=10, durability=DurabilityPolicy.TRANSIENT_LOCAL) if (
                case == 'transient local') else reliable
    pub = talker.create_publisher(Int64, TOPIC, pub_qos)
    got: list[object] = []
    listener.create_subscription(Int64, TOPIC, got.append, reliable)
    if case == 'raw':
        listener.create_subscription(Int64, TOPIC, got.append, reliable, raw=True)
    if case == 'with info':
        listener.create_subscription(Int64, TOPIC, lambda m, info: got.append(m), reliable)
    executor.spin_once(timeout_sec=0.0)
    assert 'publish' not in pub.__dict__
    assert all(r.publisher is not pub for r in executor._routes)


@pytest.mark.parametrize('subscribed', [False, True])
def test_a_message_of_another_type_is_refused_as_rclpy_refuses_it(pair, subscribed):
    talker, listener, executor = pair
    pub = talker.create_publisher(Int64, TOPIC, 10)
    if subscribed:
        listener.create_subscription(Int64, TOPIC, lambda m: None, 10)
    route_of(executor, pub)
    with pytest.raises(TypeError, match='Expected'):
        pub.publish(QoSProfile(depth=1))


def test_a_publish_from_another_thread_reaches_the_subscriber_through_dds(pair, spin_until):
    talker, listener, executor = pair
    pub = talker.create_publisher(Int64, TOPIC, 10)
    got: list[int] = []
    listener.create_subscription(Int64, TOPIC, lambda m: got.append(m.data), 10)
    route = route_of(executor, pub)
    spin_until(executor, lambda: pub.get_subscription_count() == 1)
    worker = threading.Thread(target=pub.publish, args=(Int64(data=7),))
    worker.start()
    worker.join()
    spin_until(executor, lambda: got == [7])
    assert route.dds and route.direct == 0


def test_off_by_default_and_removed_with_the_node(context):
    talker = Node('ipc_plain', context=context)
    plain = LeanExecutor(context=context)
    plain.add_node(talker)
    pub = talker.create_publisher(Int64, TOPIC, 10)
    plain.spin_once(timeout_sec=0.0)
    assert 'publish' not in pub.__dict__
    plain.shutdown(timeout_sec=0.0)
    routed = LeanExecutor(context=context, intra_process=True)
    routed.add_node(talker)
    routed.spin_once(timeout_sec=0.0)
    assert 'publish' in pub.__dict__
    routed.remove_node(talker)
    assert 'publish' not in pub.__dict__
    routed.shutdown(timeout_sec=0.0)
    talker.destroy_node()


def test_the_context_shutting_down_in_a_direct_callback_ends_the_spin(pair, context):
    talker, listener, executor = pair
    pub = talker.create_publisher(Int64, TOPIC, 10)
    got: list[int] = []

    def on_number(msg: Int64) -> None:
        got.append(msg.data)
        if msg.data == 2:
            rclpy.try_shutdown(context=context)

    listener.create_subscription(Int64, TOPIC, on_number, 10)
    route_of(executor, pub)
    for k in range(5):
        pub.publish(Int64(data=k))
    with pytest.raises(ExternalShutdownException):
        executor.spin_once(timeout_sec=1.0)
    assert got == [0, 1, 2]  # the rest is not delivered into a shut-down context
