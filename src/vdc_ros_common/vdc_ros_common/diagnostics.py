"""Fault and health reports on ``/diagnostics`` (diagnostic_msgs/DiagnosticArray).

Every node of the suite reports through the standard diagnostics topic, so that
``rqt_robot_monitor``, a diagnostics aggregator and the recorder all see the same events:
once when a fault condition starts or ends (an *event*), and once a second with its
counters (a *summary*). Values are strings, as the message defines them; each key carries
its unit in brackets.

The topic is the relative ``diagnostics``: in the root namespace that is the standard
``/diagnostics``; a node pushed into ``/arm1`` reports on ``/arm1/diagnostics``, so two
graphs on one domain keep their reports apart (each recorder records its own namespace).
A monitor of a namespaced graph subscribes, or remaps, ``/arm1/diagnostics``.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping

from builtin_interfaces.msg import Time
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from rclpy.node import Node
from rclpy.qos import HistoryPolicy, QoSProfile, ReliabilityPolicy

TOPIC = 'diagnostics'  # relative: <namespace>/diagnostics
OK = DiagnosticStatus.OK
WARN = DiagnosticStatus.WARN
ERROR = DiagnosticStatus.ERROR
QOS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=100,
                 reliability=ReliabilityPolicy.RELIABLE)


def _text(value: object) -> str:
    if isinstance(value, float):
        return f'{value:.6g}'
    return str(value)


class Diagnostics:
    """Publishes one node's DiagnosticStatus on ``diagnostics`` (in the node's namespace).

    Args:
        node: the publishing node.
        hardware_id: the status's ``hardware_id``.
        stamp: the stamp of each array (default: the node's clock now); the hardware
            bridge passes its simulated time in lock-step, where it is the /clock source.
    """

    def __init__(self, node: Node, hardware_id: str = '',
                 stamp: Callable[[], Time] | None = None) -> None:
        self.node = node
        self.stamp = stamp or (lambda: node.get_clock().now().to_msg())
        self.name = node.get_fully_qualified_name()
        self.hardware_id = hardware_id
        self.publisher = node.create_publisher(DiagnosticArray, TOPIC, QOS)

    def publish(self, level: bytes, message: str, values: Mapping[str, object]) -> None:
        """Publish one status now (stamped with ``stamp``: the node's clock by default).

        Args:
            level: OK, WARN or ERROR (DiagnosticStatus levels, one byte).
            message: one line saying what happened.
            values: key [unit] -> value.
        """
        status = DiagnosticStatus(level=level, name=self.name, message=message,
                                  hardware_id=self.hardware_id,
                                  values=[KeyValue(key=k, value=_text(v))
                                          for k, v in values.items()])
        array = DiagnosticArray(status=[status])
        array.header.stamp = self.stamp()
        self.publisher.publish(array)
