"""ROS 2 node: replay a recorded bag on its original topics.

Publishes every message of the bag (serialized, as recorded) on its topic, in recorded
order, with the recorded timing scaled by ``rate`` (2.0 = twice as fast). ``/clock`` is
replayed when the bag has it; otherwise, with ``publish_clock``, the node publishes the bag
time on ``/clock`` so that sim-time nodes follow the replay.

Options: ``rate``, ``loop`` (start over at the end; the log says when each pass ends),
``topics`` (keep only these; empty = all), ``start_offset`` [s into the bag],
``wait_for_subscribers``.

The start, as ``ros2 bag play`` does it: by default (``wait_for_subscribers`` 0) the replay
starts at once, whoever listens. With ``wait_for_subscribers`` N each replayed topic waits
for its own N subscribers: a topic flows once it has had them for 0.5 s in a row
(``vdc_common.start_gate.StartGate``: DDS matches the readers the graph shows), and the
bag's clock starts with the first topic that flows. A topic still short of subscribers
sends nothing meanwhile (its messages of that time are skipped and counted) and joins the
replay, at the bag time then reached, once its subscribers are there. So a lone ``ros2
topic hz /encoder`` gets ``/encoder`` while ``/pressures`` waits for a listener. The log
says which topics it waits for: one line naming them (``/pressures (0/1)``) at once and
every 5 s while any waits, one when the replay starts and one per topic that joins later;
the last line counts what was skipped per topic.

Open-loop re-run of a controller (``pace_topic``): the messages are grouped by their stamp
(header stamp, or the /clock value), and the replay sends tick k's group only after it has
received k messages on ``pace_topic`` (the controller's ``valve_command``). A lock-step
controller then sees exactly the recorded samples, one tick at a time, and no queue can
overflow; its commands can be compared with the recorded ones. A paced replay waits for at
least one subscriber per topic and a publisher on ``pace_topic`` (tick 0 sent to nobody
would never be answered).

Run: ``ros2 run vdc_bags replay --ros-args -p bag:=bags/run1/vdc_bsi -p rate:=2.0``
"""

from __future__ import annotations

import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import rclpy
from rclpy.clock import Clock, ClockType
from rclpy.executors import ExternalShutdownException
from rclpy.node import Node
from rosbags.highlevel import AnyReader
from rosgraph_msgs.msg import Clock as ClockMsg

from vdc_bags.recorder_node import message_class
from vdc_common.ranges import NON_NEGATIVE
from vdc_common.start_gate import StartGate
from vdc_interfaces.msg import ValveCommand
from vdc_ros_common import topics
from vdc_ros_common.node_main import flush_publishers, run_node
from vdc_ros_common.params import ParameterError, RangedParameters, declare_tree
from vdc_ros_common.timeutil import to_time

DEFAULTS: dict[str, Any] = {
    'bag': '',
    'rate': 1.0,
    'loop': False,
    'topics': [''],
    'start_offset': 0.0,
    'publish_clock': True,
    'wait_for_subscribers': 0,
    'pace_topic': '',
}
DESCRIPTIONS = {
    'bag': 'rosbag2 directory to replay [path]',
    'rate': 'playback speed factor; 0 = as fast as possible [-]',
    'loop': 'start over at the end [-]',
    'topics': 'topics to replay (names as recorded); empty = all [topic]',
    'start_offset': 'skip this much of the bag [s]',
    'publish_clock': 'publish the bag time on /clock when the bag has no /clock [-]',
    'wait_for_subscribers': 'subscribers each replayed topic needs before the start; 0 = '
                            'start at once, as ros2 bag play does [-]',
    'pace_topic': 'open-loop re-run: send tick k after k messages on this topic [topic]',
}
#: The paced replay's time of a message without a stamp: before every tick [ns].
UNSTAMPED = -1
#: How often the bag's load asks whether the node is being stopped [messages].
STOP_CHECK = 10_000
#: Valid ranges (``RangedParameters``).
RANGES = {'rate': NON_NEGATIVE, 'start_offset': NON_NEGATIVE}


class ReplayNode(RangedParameters, Node):
    """Publishes a bag's messages with their recorded timing."""

    #: The node's default name (``ros2 run`` without ``-r __node:=``).
    NAME = 'replay'

    def __init__(self) -> None:
        super().__init__(self.NAME)
        values = declare_tree(self, DEFAULTS, DESCRIPTIONS, ranges=RANGES)
        for name, valid in RANGES.items():
            valid.check(name, values[name], ParameterError)
        self.rate = float(values['rate'])
        offset = float(values['start_offset'])
        path = Path(str(values['bag']))
        if not (path / 'metadata.yaml').exists():
            raise ParameterError(f'bag = {str(path)!r}: not a rosbag2 directory')
        wanted = {t for t in values['topics'] if t}
        self.loop = bool(values['loop'])
        self.paced = bool(values['pace_topic'])
        self.required = int(values['wait_for_subscribers'])
        if self.paced:
            self.required = max(self.required, 1)
        # A Ctrl-C while a long bag loads (the context shut down) ends the load, and the
        # start (node_main.run_nodes): signals are counted, not raised, while nodes build.
        self.messages, types = self.load(path, wanted, offset, self.paced,
                                         stopped=lambda: not self.context.ok())
        if not self.messages:
            raise ParameterError(f'bag = {str(path)!r}: nothing to replay')
        self.publishers_: dict[str, Any] = {
            topic: self.create_publisher(message_class(msgtype), topic, topics.DATA_QOS)
            for topic, msgtype in types.items()}
        self.clock_pub = None
        if bool(values['publish_clock']) and '/clock' not in types:
            self.clock_pub = self.create_publisher(ClockMsg, '/clock', topics.DATA_QOS)
        self.pace_sub = None
        self.pace_count = 0
        self.groups = 0
        self.group_stamp: int | None = None
        if self.paced:
            # The paced node answers each tick with a command (vdc_interfaces/ValveCommand).
            self.pace_sub = self.create_subscription(
                ValveCommand, str(values['pace_topic']), self.on_pace, topics.DATA_QOS)
        self.index = 0
        self.started = False
        self.gate = StartGate()
        # wait_for_subscribers: each topic's own gate, and what it skipped while closed.
        self.topic_gates = {topic: StartGate() for topic in self.publishers_}
        self.flowing: set[str] = set()
        self.skipped: dict[str, int] = {}
        self.next_topic_check = 0.0
        self.passes = 0  # loop: passes over the bag completed
        self.start_wall = 0.0
        self.next_wait_log = 0.0
        steady = Clock(clock_type=ClockType.STEADY_TIME)
        self.create_timer(0.001, self.pump, clock=steady)
        self.get_logger().info(
            f'replaying {len(self.messages)} messages of {len(types)} topics from {path} '
            f'at rate {self.rate:g}{" (paced)" if self.paced else ""}')

    @staticmethod
    def load(path: Path, wanted: set[str], offset: float, by_stamp: bool,
             stopped: Callable[[], bool] = lambda: False
             ) -> tuple[list[tuple[str, int, bytes]], dict[str, str]]:
        """Messages (topic, time, raw) after the offset and the replayed topics' types.

        The time is the log time, or with ``by_stamp`` the message's own stamp (header
        stamp or /clock value), and the list is then sorted by it. A message without a stamp
        (``run_start``, ``robot_description``) gets ``UNSTAMPED``: it goes out first, outside
        the paced ticks.

        Raises:
            ExternalShutdownException: ``stopped()`` became true during the load (asked
                every ``STOP_CHECK`` messages).
        """
        with AnyReader([path]) as reader:
            conns = [c for c in reader.connections if not wanted or c.topic in wanted]
            types = {c.topic: c.msgtype for c in conns}
            start = reader.start_time + int(offset * 1e9)
            messages = []
            for c, t, raw in reader.messages(connections=conns, start=start):
                if len(messages) % STOP_CHECK == 0 and stopped():
                    raise ExternalShutdownException(f'stopped while loading {path}')
                if by_stamp:
                    msg = reader.deserialize(raw, c.msgtype)
                    stamp = msg.clock if hasattr(msg, 'clock') else getattr(
                        getattr(msg, 'header', None), 'stamp', None)
                    t = (UNSTAMPED if stamp is None
                         else int(stamp.sec) * 1_000_000_000 + int(stamp.nanosec))
                messages.append((c.topic, t, bytes(raw)))
        if by_stamp:
            messages.sort(key=lambda m: m[1])
        return messages, types

    def on_pace(self, msg: Any) -> None:
        """One answer from the paced node: the next trigger may go."""
        del msg
        self.pace_count += 1
        self.pump()

    def missing(self) -> list[str]:
        """What the start still waits for: topics short of subscribers, the pace publisher."""
        short = [f'{t} ({n}/{self.required})' for t, n in
                 ((t, self.count_subscribers(t)) for t in self.publishers_
                  if t not in self.flowing)
                 if n < self.required]
        if self.pace_sub is not None and self.pace_sub.get_publisher_count() == 0:
            short.append(f'a publisher on {self.pace_sub.topic_name}')
        return short

    def log_wait(self, now: float, missing: list[str] | None = None) -> None:
        """Say what the replay waits for (``missing()`` unless given): at once, then every 5 s."""
        if now < self.next_wait_log:
            return
        if missing is None:
            missing = self.missing()
        if missing:
            self.next_wait_log = now + 5.0
            self.get_logger().info(
                f'waiting for subscribers (wait_for_subscribers={self.required}): '
                + ', '.join(missing))

    def update_topics(self, now: float) -> tuple[list[str], bool]:
        """Open the gate of each topic whose subscribers have been there for 0.5 s.

        Returns the topics that started to flow now, and whether a topic has its
        subscribers but not yet for 0.5 s (pending). After the start it asks at most every
        0.1 s (a graph query per topic). A topic that flows stays open, as a publisher of
        ``ros2 bag play`` does when its subscriber leaves.
        """
        if self.started and now < self.next_topic_check:
            return [], False
        self.next_topic_check = now + 0.1
        opened, pending = [], False
        for topic, gate in self.topic_gates.items():
            if topic in self.flowing:
                continue
            ready = self.count_subscribers(topic) >= self.required
            if gate.update(ready, now):
                self.flowing.add(topic)
                opened.append(topic)
            elif ready:
                pending = True
        return opened, pending

    def start(self, now: float) -> bool:
        """True once the replay runs; until then, say what it waits for."""
        if self.required == 0:
            self.flowing = set(self.publishers_)
        elif self.paced:
            # Every topic and the pace publisher: tick 0 sent to nobody is never answered.
            missing = self.missing()
            self.log_wait(now, missing)
            if not self.gate.update(not missing, now):
                return False  # 0.5 s more: let DDS finish matching the readers shown
            self.flowing = set(self.publishers_)
        else:
            _, pending = self.update_topics(now)
            self.log_wait(now)
            # A topic whose subscribers came with the first one's starts with it: a recorder
            # subscribing every topic at once gets every message.
            if not self.flowing or pending:
                return False
        self.started = True
        self.start_wall = now
        waiting = sorted(set(self.publishers_) - self.flowing)
        self.get_logger().info('replay started' + (
            f'; {", ".join(waiting)} wait for subscribers' if waiting else ''))
        return True

    def pump(self) -> None:
        """Publish every message that is due (by time, or by pace)."""
        now = time.monotonic()
        if not self.started and not self.start(now):
            return
        if len(self.flowing) < len(self.publishers_):
            for topic in self.update_topics(now)[0]:
                self.get_logger().info(
                    f'{topic}: {self.required} subscriber(s), playing it from here '
                    f'({self.skipped.get(topic, 0)} messages skipped before)')
            self.log_wait(now)
        first = self.messages[0][1]
        elapsed_ns = (time.monotonic() - self.start_wall) * 1e9 * self.rate
        while self.index < len(self.messages):
            topic, stamp, raw = self.messages[self.index]
            if self.paced and stamp == UNSTAMPED:
                self.publishers_[topic].publish(raw)
                self.index += 1
                continue
            if self.paced:
                if stamp != self.group_stamp:
                    if self.pace_count < self.groups:
                        break  # tick k waits for the answers to ticks 0..k-1
                    self.group_stamp = stamp
                    self.groups += 1
            elif self.rate > 0.0 and stamp - first > elapsed_ns:
                break
            if self.clock_pub is not None:
                self.clock_pub.publish(ClockMsg(clock=to_time(stamp)))
            if topic in self.flowing:
                self.publishers_[topic].publish(raw)
            else:
                self.skipped[topic] = self.skipped.get(topic, 0) + 1
            self.index += 1
        if self.index >= len(self.messages):
            self.finished()

    def finished(self) -> None:
        """End of the bag: loop or stop."""
        if self.loop:
            self.passes += 1
            self.get_logger().info(f'pass {self.passes} complete: {self.index} messages; '
                                   'starting over (loop)')
            self.index = 0
            self.start_wall = time.monotonic()
            return
        skipped = sum(self.skipped.values())
        self.get_logger().info(
            f'replay complete: {self.index - skipped} messages' + (
                ' (skipped, short of subscribers: ' + ', '.join(
                    f'{t} {n}' for t, n in sorted(self.skipped.items())) + ')'
                if skipped else ''))
        flush_publishers(self)
        rclpy.try_shutdown()


def main(args: list[str] | None = None) -> int:
    """Entry point of ``ros2 run vdc_bags replay``."""
    return run_node(ReplayNode, args)


if __name__ == '__main__':
    raise SystemExit(main())
