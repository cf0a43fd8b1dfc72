"""``LeanExecutor`` against rclpy's executor contract, on real rclpy and Fast DDS in-process.

Each test spins real nodes: messages go through the middleware, services are called by a
real client, and the context's shutdown ends the spin as Ctrl-C does.
"""

import os

import pytest

if not os.environ.get('CI'):
    pytest.importorskip('rclpy', reason='needs ROS 2: run through make test')

import rclpy  # noqa: E402
from rcl_interfaces.srv import GetParameters  # noqa: E402
from rclpy.executors import ExternalShutdownException  # noqa: E402
from rclpy.node import Node  # noqa: E402
from std_msgs.msg import Int64  # noqa: E402

from vdc_ros_common.lean_executor import LeanExecutor  # noqa: E402

pytestmark = pytest.mark.ros


@pytest.fixture
def spun(context):
    """``spun(name)``: a node in a fresh LeanExecutor; both are torn down after the test."""
    made: list[tuple[Node, LeanExecutor]] = []

    def make(name: str) -> tuple[Node, LeanExecutor]:
        node = Node(name, context=context)
        executor = LeanExecutor(context=context)
        executor.add_node(node)
        made.append((node, executor))
        return node, executor

    yield make
    for node, executor in made:
        executor.shutdown(timeout_sec=0.0)
        node.destroy_node()


def test_timers_subscriptions_in_order_and_every_message(context, spun, spin_until):
    node, executor = spun('lean_pub_sub')
    got: list[int] = []
    pub = node.create_publisher(Int64, 'lean_numbers', 100)
    node.create_subscription(Int64, 'lean_numbers', lambda m: got.append(m.data), 100)
    sent = iter(range(200))

    def on_timer() -> None:
        for _ in range(5):
            value = next(sent, None)
            if value is not None:
                pub.publish(Int64(data=value))

    spin_until(executor, lambda: pub.get_subscription_count() == 1)
    node.create_timer(0.002, on_timer)
    spin_until(executor, lambda: len(got) == 200)
    assert got == list(range(200))
    assert executor.callbacks >= 200 + 40


def test_an_entity_made_or_destroyed_in_a_callback_takes_effect(context, spun, spin_until):
    """A timer created in a callback runs; one destroyed in its own callback runs no more."""
    node, executor = spun('lean_entities')
    calls = {'once': 0, 'later': 0}
    timers = {}

    def once() -> None:
        calls['once'] += 1
        node.destroy_timer(timers['once'])
        timers['later'] = node.create_timer(0.001, later)

    def later() -> None:
        calls['later'] += 1

    timers['once'] = node.create_timer(0.001, once)
    spin_until(executor, lambda: calls['later'] >= 20)
    assert calls['once'] == 1


def test_parameter_services_answer_a_real_client(context, spin_until):
    """What ``ros2 param get`` does: a GetParameters request, answered while it spins."""
    server = Node('lean_server', context=context)
    server.declare_parameter('gain', 4.5)
    caller = Node('lean_caller', context=context)
    executor = LeanExecutor(context=context)
    executor.add_node(server)
    executor.add_node(caller)
    client = caller.create_client(GetParameters, '/lean_server/get_parameters')
    spin_until(executor, client.service_is_ready)
    future = client.call_async(GetParameters.Request(names=['gain']))
    spin_until(executor, future.done)
    assert future.result().values[0].double_value == 4.5
    executor.shutdown()
    server.destroy_node()
    caller.destroy_node()


@pytest.mark.parametrize('event_period', [0.0, 0.1])
def test_qos_events_reach_their_callback_with_nothing_else_to_wake_the_wait(context,
                                                                           event_period):
    """An incompatible QoS (best-effort publisher, reliable subscription) is reported."""
    import threading

    from rclpy.event_handler import PublisherEventCallbacks, SubscriptionEventCallbacks
    from rclpy.qos import QoSProfile, ReliabilityPolicy

    node = Node('lean_events', context=context)
    executor = LeanExecutor(context=context, event_period=event_period)
    executor.add_node(node)
    seen: list[str] = []
    node.create_publisher(
        Int64, 'lean_qos', QoSProfile(depth=1, reliability=ReliabilityPolicy.BEST_EFFORT),
        event_callbacks=PublisherEventCallbacks(
            incompatible_qos=lambda event: seen.append('publisher')))
    node.create_subscription(
        Int64, 'lean_qos', lambda m: None,
        QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE),
        event_callbacks=SubscriptionEventCallbacks(
            incompatible_qos=lambda event: seen.append('subscription')))
    spinner = threading.Thread(target=executor.spin, daemon=True)
    spinner.start()
    try:
        import time

        deadline = time.monotonic() + 10.0
        while time.monotonic() < deadline and len(set(seen)) < 2:
            time.sleep(0.01)
        assert set(seen) == {'publisher', 'subscription'}
    finally:
        executor.shutdown()
        spinner.join(timeout=5.0)
        node.destroy_node()
    assert not spinner.is_alive()


def test_a_wait_between_event_polls_ends_at_the_next_poll(context):
    """Between polls the events are not in the wait set: an endless wait must end at the poll.

    Otherwise an event arriving while nothing else wakes the node would never be seen.
    """
    import threading
    import time

    node = Node('lean_poll', context=context)
    node.create_publisher(Int64, 'lean_poll', 1)  # with rclpy's default event handlers
    executor = LeanExecutor(context=context, event_period=0.3)
    executor.add_node(node)
    executor.spin_once(timeout_sec=0.0)  # polls the events; the next poll is 0.3 s on
    began = time.monotonic()
    waiter = threading.Thread(target=executor.spin_once, daemon=True)  # timeout: none
    waiter.start()
    waiter.join(timeout=5.0)
    took = time.monotonic() - began
    executor.shutdown(timeout_sec=0.0 if waiter.is_alive() else None)
    node.destroy_node()
    assert not waiter.is_alive(), 'spin_once() did not wake for the event poll'
    assert 0.2 < took < 2.0


def test_a_coroutine_callback_runs_as_a_task(context, spun, spin_until):
    node, executor = spun('lean_coroutine')
    done: list[bool] = []

    async def callback() -> None:
        done.append(True)
        timer.cancel()

    timer = node.create_timer(0.001, callback)
    spin_until(executor, lambda: bool(done))
    assert done == [True]


def test_the_context_shutting_down_in_a_callback_ends_the_spin(context, spun):
    """``rclpy.try_shutdown`` in a callback (a bounded run's end) ends ``spin`` quietly."""
    node, executor = spun('lean_shutdown')
    ticks: list[int] = []

    def on_timer() -> None:
        ticks.append(1)
        if len(ticks) == 3:
            rclpy.try_shutdown(context=context)

    node.create_timer(0.001, on_timer)
    executor.spin()
    assert len(ticks) == 3


def test_the_context_shutting_down_during_the_wait_wakes_it(context, spun):
    """Ctrl-C's handler shuts the context down from outside: the wait ends at once."""
    import threading
    import time

    _, executor = spun('lean_wait')
    threading.Timer(0.2, rclpy.try_shutdown, kwargs={'context': context}).start()
    start = time.monotonic()
    with pytest.raises(ExternalShutdownException):
        while time.monotonic() - start < 10.0:  # (a wakeup by add_node comes first)
            executor.spin_once(timeout_sec=5.0)
    assert time.monotonic() - start < 2.0


def test_shutdown_from_another_thread_ends_the_spin(context, spun):
    import threading

    _, executor = spun('lean_stop')
    thread = threading.Thread(target=executor.spin)
    thread.start()
    assert executor.shutdown(timeout_sec=5.0)
    thread.join(timeout=5.0)
    assert not thread.is_alive()


def test_with_a_spin_margin_each_timer_is_reached_by_polling(context, spin_until):
    """spin_margin: the wait ends early and zero-timeout polls meet the timer, every period.

    Each period: one wakeup ends the wait ``spin_margin`` early (nothing ready), then polls
    until the timer is due and runs it. Without the margin: no poll, one wakeup a period.
    """
    from rclpy.clock import Clock, ClockType

    def run(margin: float) -> tuple[int, int, int]:
        node = Node(f'lean_spin_{int(margin * 1e6)}', context=context)
        calls: list[int] = []
        node.create_timer(0.005, lambda: calls.append(1),
                          clock=Clock(clock_type=ClockType.STEADY_TIME))
        executor = LeanExecutor(context=context, spin_margin=margin)
        executor.add_node(node)
        spin_until(executor, lambda: len(calls) >= 40)
        executor.shutdown(timeout_sec=0.0)
        node.destroy_node()
        return len(calls), executor.spins, executor.wakeups

    counts = {margin: run(margin) for margin in (0.0, 0.002)}
    calls, spins, wakeups = counts[0.0]
    assert spins == 0 and wakeups <= calls + 5
    calls, spins, wakeups = counts[0.002]
    assert spins >= calls - 2, counts
    assert wakeups >= 2 * calls - 3, counts


def test_a_message_arriving_during_the_spin_is_taken_before_the_timer(context, spin_until):
    """The poll before a timer takes messages as a sleeping wait would, in time order.

    Timer every 50 ms, spin margin 40 ms (the executor's own bound is the parameter's
    range); a message published 20 ms after a tick arrives inside the spin window and must
    be handled before the next tick, not after it.
    """
    import threading
    import time

    from rclpy.clock import Clock, ClockType

    node = Node('lean_spin_order', context=context)
    pub_node = Node('lean_spin_order_pub', context=context)
    pub = pub_node.create_publisher(Int64, 'lean_spin_order', 10)
    order: list[str] = []
    node.create_subscription(Int64, 'lean_spin_order', lambda m: order.append('msg'), 10)
    executor = LeanExecutor(context=context, spin_margin=0.04)
    executor.add_node(node)
    spin_until(executor, lambda: pub.get_subscription_count() == 1)
    ticked = threading.Event()

    def on_timer() -> None:
        order.append('tick')
        ticked.set()

    node.create_timer(0.05, on_timer, clock=Clock(clock_type=ClockType.STEADY_TIME))

    def publish_after_the_first_tick() -> None:
        ticked.wait(10.0)
        time.sleep(0.02)
        pub.publish(Int64(data=1))

    threading.Thread(target=publish_after_the_first_tick, daemon=True).start()
    spin_until(executor, lambda: order.count('tick') >= 2)
    executor.shutdown(timeout_sec=0.0)
    node.destroy_node()
    pub_node.destroy_node()
    assert order[:3] == ['tick', 'msg', 'tick'], order
    assert executor.spins > 0


def test_only_running_wall_clock_timers_set_the_spin(context):
    """Cancelled timers and simulated-time timers say nothing about when to spin."""
    from rclpy.clock import Clock, ClockType
    from rclpy.parameter import Parameter

    from vdc_ros_common.lean_executor import wall_timer_due_ns

    node = Node('lean_due', context=context,
                parameter_overrides=[Parameter('use_sim_time', value=True)])
    sim = node.create_timer(0.001, lambda: None)  # the node's clock: simulated time
    assert node.get_clock().ros_time_is_active
    assert wall_timer_due_ns([sim]) is None
    steady = node.create_timer(0.5, lambda: None, clock=Clock(clock_type=ClockType.STEADY_TIME))
    soon = node.create_timer(0.2, lambda: None, clock=Clock(clock_type=ClockType.SYSTEM_TIME))
    due = wall_timer_due_ns([sim, steady, soon])
    assert due is not None and 0.1e9 < due <= 0.2e9
    soon.cancel()
    due = wall_timer_due_ns([sim, steady, soon])
    assert due is not None and 0.2e9 < due <= 0.5e9
    node.destroy_node()


def test_built_on_a_shut_down_context_it_fails_without_an_ignored_exception(context):
    """A signal just before the executor is built (run_nodes): one error, nothing 'ignored'."""
    import gc
    import sys

    rclpy.shutdown(context=context)
    unraisable: list[object] = []
    hook, sys.unraisablehook = sys.unraisablehook, unraisable.append
    try:
        with pytest.raises(Exception, match='context'):
            LeanExecutor(context=context)
        gc.collect()
    finally:
        sys.unraisablehook = hook
    assert unraisable == []
