"""ROS 2 node: record every topic of the graph to a rosbag2 directory (metadata.yaml + MCAP).

Like ``ros2 bag record -a -s mcap``: it polls the graph every ``discovery_period`` seconds,
subscribes (serialized, no deserialisation) to each new topic that matches ``include`` and
not ``exclude``, and writes the raw CDR bytes with rosbags' writer. Message definitions come
from rosbags' Jazzy type store, or from the ``.msg`` files the ament index points to (the
suite's own vdc_interfaces). Ctrl-C or SIGTERM closes the bag: metadata.yaml is written and
the MCAP summary finalised.

Run: ``ros2 run vdc_bringup recorder --ros-args -p output:=bags/run1``
"""

from __future__ import annotations

import importlib
import re
import time
from pathlib import Path
from typing import Any

from rclpy.clock import Clock, ClockType
from rclpy.node import Node
from rclpy.qos import HistoryPolicy, QoSProfile, ReliabilityPolicy
from rosbags.rosbag2 import StoragePlugin, Writer
from rosbags.typesys import Stores, get_types_from_msg, get_typestore

from vdc_ros_common.node_main import run_node
from vdc_ros_common.params import ParameterError, declare_tree

DEFAULTS: dict[str, Any] = {
    'output': '',
    'discovery_period': 0.2,
    'include': '.*',
    'exclude': '^/(rosout|parameter_events)$',
}
DESCRIPTIONS = {
    'output': 'bag directory to create; empty = bags/<date-time> [path]',
    'discovery_period': 'graph polling period for new topics [s]',
    'include': 'regular expression a topic name must match',
    'exclude': 'regular expression of topic names to skip',
}


def message_class(msgtype: str) -> Any:
    """Python class of a ROS type name such as ``std_msgs/msg/Header``."""
    package, kind, name = msgtype.split('/')
    return getattr(importlib.import_module(f'{package}.{kind}'), name)


def msg_definition(msgtype: str) -> str:
    """The ``.msg`` text of ``msgtype`` from its package's share directory."""
    from ament_index_python.packages import get_package_share_directory

    package, kind, name = msgtype.split('/')
    path = Path(get_package_share_directory(package)) / kind / f'{name}.msg'
    return path.read_text()


class RecorderNode(Node):
    """Records all topics, discovered as they appear."""

    def __init__(self) -> None:
        super().__init__('recorder')
        values = declare_tree(self, DEFAULTS, DESCRIPTIONS)
        period = float(values['discovery_period'])
        if not period > 0.0:
            raise ParameterError(f'discovery_period = {period}: must be > 0')
        try:
            self.include = re.compile(values['include'])
            self.exclude = re.compile(values['exclude']) if values['exclude'] else None
        except re.error as exc:
            raise ParameterError(f'include/exclude: invalid regular expression: {exc}') from None
        output = str(values['output']) or time.strftime('bags/%Y%m%d-%H%M%S')
        self.path = Path(output)
        if self.path.exists():
            raise ParameterError(f'output = {output!r}: already exists')
        self.path.parent.mkdir(parents=True, exist_ok=True)
        self.typestore = get_typestore(Stores.ROS2_JAZZY)
        self.writer = Writer(self.path, version=9, storage_plugin=StoragePlugin.MCAP)
        self.writer.open()
        self.connections: dict[str, Any] = {}
        self.counts: dict[str, int] = {}
        self.skipped: set[str] = set()
        self.closed = False
        # Steady clock: with use_sim_time the ROS clock stands still until /clock runs.
        self.create_timer(period, self.discover, clock=Clock(clock_type=ClockType.STEADY_TIME))
        self.discover()
        self.get_logger().info(f'recording to {self.path}')

    def discover(self) -> None:
        """Subscribe to topics that appeared since the last poll."""
        for topic, types in self.get_topic_names_and_types():
            if topic in self.connections or topic in self.skipped:
                continue
            if not self.include.search(topic) or (self.exclude and self.exclude.search(topic)):
                self.skipped.add(topic)
                continue
            msgtype = types[0]
            try:
                self.ensure_type(msgtype)
                cls = message_class(msgtype)
            except (ImportError, AttributeError, OSError, LookupError, ValueError) as exc:
                self.get_logger().warning(f'not recording {topic} ({msgtype}): {exc}')
                self.skipped.add(topic)
                continue
            self.connections[topic] = self.writer.add_connection(
                topic, msgtype, typestore=self.typestore)
            self.counts[topic] = 0
            self.create_subscription(cls, topic, self.writer_for(topic), self.qos_for(topic),
                                     raw=True)
            self.get_logger().info(f'recording {topic} [{msgtype}]')

    def ensure_type(self, msgtype: str) -> None:
        """Register ``msgtype`` (and what it uses) in the type store if it is not there."""
        if msgtype in self.typestore.types:
            return
        types = get_types_from_msg(msg_definition(msgtype), msgtype)
        self.typestore.register(types)

    def qos_for(self, topic: str) -> QoSProfile:
        """Reliable unless a publisher offers only best effort (it would not match)."""
        reliability = ReliabilityPolicy.RELIABLE
        for info in self.get_publishers_info_by_topic(topic):
            if info.qos_profile.reliability == ReliabilityPolicy.BEST_EFFORT:
                reliability = ReliabilityPolicy.BEST_EFFORT
        return QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=1000, reliability=reliability)

    def writer_for(self, topic: str) -> Any:
        """Callback writing one topic's serialized messages with the node's clock."""
        connection = self.connections[topic]

        def write(data: bytes) -> None:
            if self.closed:
                return
            self.writer.write(connection, self.get_clock().now().nanoseconds, data)
            self.counts[topic] += 1

        return write

    def close(self) -> None:
        """Finalise the bag (metadata.yaml, MCAP summary)."""
        if self.closed:
            return
        self.closed = True
        self.writer.close()
        total = sum(self.counts.values())
        summary = ', '.join(f'{t}: {n}' for t, n in sorted(self.counts.items()))
        print(f'[recorder] closed {self.path}: {total} messages ({summary})', flush=True)


def main(args: list[str] | None = None) -> int:
    """Entry point of ``ros2 run vdc_bringup recorder``."""
    return run_node(RecorderNode, args)


if __name__ == '__main__':
    raise SystemExit(main())
