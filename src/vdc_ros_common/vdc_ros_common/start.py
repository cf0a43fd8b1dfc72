"""The start of a run on the ROS side: the graph as the start gate reads it, and ``run_start``.

``NodeGraph`` implements ``vdc_common.start_gate.GraphView`` for one node (the plant, the
bridge): node names per topic from the graph, and for the node's own endpoints the
*matched* counts (pairwise, not merely discovered). Topic names are resolved with the
node's namespace and remap rules, as its own endpoints are.

``run_start`` (builtin_interfaces/Time, latched: reliable, transient local) carries the
first stamp of the run, published once by the node that starts it: 0 in lock-step (tick
0), the first sample's stamp in real time. A recorder started late still receives it and
counts expected messages from there (``vdc_bags.recording``).
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

from vdc_common.modes import Mode
from vdc_common.start_gate import LOCKSTEP_ROLES, StartGate, realtime_required

RUN_START = 'run_start'
RUN_START_QOS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=1,
                           reliability=ReliabilityPolicy.RELIABLE,
                           durability=DurabilityPolicy.TRANSIENT_LOCAL)


class NodeGraph:
    """``GraphView`` of ``node``, with its own publishers and subscriptions by topic.

    Args:
        node: the node reading the graph.
        publishers: the node's publishers, by the topic name it created them with.
        subscriptions: the node's subscriptions, likewise.
    """

    def __init__(self, node: Node, publishers: Mapping[str, Any],
                 subscriptions: Mapping[str, Any]) -> None:
        self.node = node
        self.own_publishers = dict(publishers)
        self.own_subscriptions = dict(subscriptions)

    def resolve(self, topic: str) -> str:
        """Fully qualified name of ``topic`` after the node's remap rules."""
        return self.node.resolve_topic_name(topic)

    def _names(self, infos: Any) -> list[str]:
        return [f'{i.node_namespace.rstrip("/")}/{i.node_name}' for i in infos]

    def publishers(self, topic: str) -> list[str]:
        """Nodes publishing ``topic``."""
        return self._names(self.node.get_publishers_info_by_topic(self.resolve(topic)))

    def subscribers(self, topic: str) -> list[str]:
        """Nodes subscribing ``topic``."""
        return self._names(self.node.get_subscriptions_info_by_topic(self.resolve(topic)))

    def subscriber_count(self, topic: str) -> int:
        """Subscriptions matched with our publisher on ``topic``, else those in the graph."""
        pub = self.own_publishers.get(topic)
        if pub is not None:
            return pub.get_subscription_count()
        return self.node.count_subscribers(self.resolve(topic))

    def matched_publishers(self, topic: str) -> int:
        """Publishers matched with our subscription on ``topic`` (0 without one)."""
        sub = self.own_subscriptions.get(topic)
        return 0 if sub is None else sub.get_publisher_count()


def lockstep_gate(required: Mapping[str, int]) -> StartGate:
    """The start gate of a lock-step run: controller, trajectory and ``required``."""
    return StartGate(roles=LOCKSTEP_ROLES, required=required)


def start_gate(mode: Mode, required: Mapping[str, int]) -> StartGate:
    """The start gate of a run in ``mode``.

    Lock-step: ``lockstep_gate``. Real time: ``required`` without /clock
    (``vdc_common.start_gate.realtime_required``), no roles.
    """
    if mode is Mode.LOCKSTEP:
        return lockstep_gate(required)
    return StartGate(required=realtime_required(required))
