"""Intra-process delivery for rclpy: a message for this process's own subscriptions is a call.

rclcpp has intra-process communication (``use_intra_process_comms``); rclpy 7.1 has none.
When two nodes of one process talk over a topic, every message is serialized, written into
the publisher's Fast DDS history, copied into the subscriber's, read back and deserialized,
and each step wakes the executor. In the composed lock-step loop that transport is half
the CPU of a tick (``bench/bench_lockstep.py``: py-spy, publish 24 % and take 21 %).

A ``Route`` replaces one publisher's ``publish`` (an attribute on that instance; the class
is untouched). While every subscription matched with the publisher is one of the
``local`` ones (the executor's own nodes), a message is not written to DDS at all: it is
queued, and the executor calls each local subscription's callback with the same object.
Once a subscription elsewhere is matched (a recorder, ``ros2 topic echo``, a node of
another process or another executor), the route publishes on DDS for good, and the local
subscriptions get the message through DDS as before. The switch is one way (a message a
local subscription still holds from DDS can then never be overtaken by a queued one), and
holds each local subscription until what is queued for it has been called
(``LocalQueue.hold``), so each subscription sees one topic's messages in the order they
were published, exactly once. rclcpp instead publishes to both and has the local readers
ignore local writers (``ignore_local_publications``), a subscription option rclpy does not
offer.

A route is made only for what the direct call can serve as DDS would:

* a volatile publisher (a transient local one keeps its messages for late joiners);
* every subscription of the executor's nodes on the topic takes the publisher's type, as
  a message (not ``raw``, no message info), with a QoS that ``qos_check_compatible``
  does not find incompatible; otherwise the publisher is left as it is.

A volatile publisher with no local subscription gets a route too: it skips ``publish``
while nothing is matched, which DDS would have sent to no one (a volatile writer keeps
nothing for a reader that matches later).

The contract the direct call adds is rclcpp's for a shared message: **a publisher does not
change a message after publishing it**, since the local subscriptions get that very
object (the suite's loop nodes build each message new; ``RobotState`` refills its
JointState, which no node of the loop subscribes to). A publish from another thread than
the executor's, or of serialized bytes, goes to DDS (and switches the route) as before.
"""

from __future__ import annotations

import threading
from collections import deque
from collections.abc import Callable, Iterable
from typing import Any

from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, QoSCompatibility, qos_check_compatible
from rclpy.subscription import Subscription

#: One direct delivery: the subscription's callback and the message.
Entry = tuple[Callable[[Any], Any], Any]


class LocalQueue:
    """The direct deliveries waiting for the executor, and the subscriptions held behind them.

    When a route switches to DDS while deliveries of it are still queued (the executor runs
    at most ``LOCAL_BUDGET`` of them between two waits), its next message comes through
    DDS, and a take from the subscription would overtake them. The switch therefore
    *holds* each local subscription until the last queued entry for it has been called;
    the executor does not take from a held subscription (``held``), which stays ready.
    """

    def __init__(self) -> None:
        self.entries: deque[Entry] = deque()
        #: id(callback) -> its last queued entry at the switch.
        self.held: dict[int, Entry] = {}
        # pop() and hold() (a switch from another thread) under one lock: a hold never
        # names an entry already called.
        self._lock = threading.Lock()

    def __bool__(self) -> bool:
        return bool(self.entries)

    def put(self, callback: Callable[[Any], Any], msg: Any) -> None:
        """Queue ``callback(msg)``."""
        self.entries.append((callback, msg))

    def pop(self) -> Entry:
        """The oldest entry; a hold that ends with it is released."""
        with self._lock:
            entry = self.entries.popleft()
            held = self.held
            if held and held.get(id(entry[0])) is entry:
                del held[id(entry[0])]
            return entry

    def drop(self, callback_ids: set[int]) -> None:
        """Remove the entries (and holds) of the callbacks with these ids."""
        with self._lock:
            kept = [e for e in self.entries if id(e[0]) not in callback_ids]
            self.entries.clear()
            self.entries.extend(kept)
            for key in callback_ids:
                self.held.pop(key, None)

    def hold(self, callbacks: Iterable[Callable[[Any], Any]]) -> None:
        """Hold each of ``callbacks``' subscriptions behind its last queued entry."""
        with self._lock:
            entries = list(self.entries)  # one copy: an append meanwhile does not disturb
            for callback in callbacks:
                last = next((e for e in reversed(entries) if e[0] is callback), None)
                if last is not None:
                    self.held[id(callback)] = last


def servable(publisher: Any, subscription: Subscription) -> bool:
    """Whether a direct call gives ``subscription`` what DDS would from ``publisher``."""
    if subscription.msg_type is not publisher.msg_type or subscription.raw:
        return False
    if subscription._callback_type is not Subscription.CallbackType.MessageOnly:
        return False
    # WARNING: a policy left to the system default, which one middleware in one process
    # resolves the same way for both ends.
    compatibility, _ = qos_check_compatible(publisher.qos_profile, subscription.qos_profile)
    return compatibility != QoSCompatibility.ERROR


class Route:
    """One publisher's ``publish``, with direct delivery to the local subscriptions.

    Args:
        publisher: the rclpy publisher; its ``publish`` is replaced by ``install``.
        local: the executor's subscriptions on its topic (each ``servable``).
        queue: where direct deliveries wait for the executor.
        thread: the executor's thread id; a publish from another thread goes to DDS.
        dds: start on DDS (a route rebuilt after it had switched).
    """

    def __init__(self, publisher: Any, local: list[Subscription], queue: LocalQueue,
                 thread: int, dds: bool = False) -> None:
        self.publisher = publisher
        self.callbacks = [sub.callback for sub in local]
        self.queue = queue
        self.thread = thread
        #: On DDS for good (matched elsewhere, or a publish it could not serve directly).
        self.dds = dds
        self._count = publisher.handle.get_subscription_count
        self._publish = type(publisher).publish.__get__(publisher)
        #: Messages delivered by direct call, and skipped with no subscriber at all [-].
        self.direct = 0
        self.skipped = 0

    def install(self) -> None:
        """Replace the publisher's ``publish`` with this route's."""
        self.publisher.publish = self.publish

    def uninstall(self) -> None:
        """Give the publisher its own ``publish`` back."""
        if self.publisher.__dict__.get('publish') == self.publish:
            del self.publisher.publish

    def publish(self, msg: Any) -> None:
        """Publish ``msg``: by direct call while nothing else is matched, else on DDS."""
        if self.dds:
            self._publish(msg)
            return
        if not isinstance(msg, (self.publisher.msg_type, bytes)):  # as rclpy's publish
            raise TypeError(f'Expected {self.publisher.msg_type}, got {type(msg)}')
        callbacks = self.callbacks
        elsewhere = self._count() > len(callbacks)
        if not callbacks:
            if elsewhere:  # nothing local to overtake: no switch needed
                self._publish(msg)
            else:
                self.skipped += 1
            return
        if elsewhere or isinstance(msg, bytes) or threading.get_ident() != self.thread:
            self.dds = True
            self.queue.hold(callbacks)  # what is queued is called before DDS is taken
            self._publish(msg)
            return
        put = self.queue.put
        for callback in callbacks:
            put(callback, msg)
        self.direct += 1


def build_routes(nodes: Iterable[Node], queue: LocalQueue, thread: int,
                 on_dds: set[int]) -> list[Route]:
    """The routes of ``nodes``' publishers (not yet installed).

    ``on_dds``: ids of publishers whose earlier route had switched to DDS; theirs starts
    there.
    """
    nodes = list(nodes)
    by_topic: dict[str, list[Subscription]] = {}
    for node in nodes:
        for sub in node.subscriptions:
            by_topic.setdefault(sub.topic_name, []).append(sub)
    routes = []
    for node in nodes:
        for pub in node.publishers:
            if pub.qos_profile.durability != DurabilityPolicy.VOLATILE:
                continue
            local = by_topic.get(pub.topic_name, [])
            if not all(servable(pub, sub) for sub in local):
                continue
            routes.append(Route(pub, local, queue, thread, dds=id(pub) in on_dds))
    return routes
