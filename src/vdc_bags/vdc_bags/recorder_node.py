"""ROS 2 node: record every topic of the graph to a rosbag2 directory (metadata.yaml + MCAP).

Like ``ros2 bag record -a -s mcap``: it polls the graph every ``discovery_period`` seconds,
subscribes (serialized, no deserialisation) to each new topic that matches ``include`` (by
default every topic of its own namespace, ``namespace_pattern``) and not ``exclude``, once
it has a publisher (whose QoS it then follows, ``qos_for``), and
writes the raw CDR bytes with rosbags' writer. The subscriptions sit on a second node that
no executor spins, and every ``POLL_PERIOD`` one timer callback takes all that is ready on
each (``poll``): one Python wakeup per poll instead of one executor callback per message.
Message definitions come from rosbags' Jazzy type store, or from the ``.msg`` files the
ament index points to (the suite's own vdc_interfaces). Ctrl-C or SIGTERM closes the bag:
metadata.yaml is written and the MCAP summary finalised.

Evidence first:

* Every ``flush_period`` the open MCAP chunk is closed and flushed to disk, so a SIGKILL
  loses at most that much; ``python -m vdc_bags.recover BAG`` rebuilds such a bag.
* For topics with a known rate (``expected_rates``, ``topic=Hz``) the header stamps give
  expected-versus-received counts (``vdc_bags.recording``) from the run's start, which
  the plant or the bridge announces on the latched ``run_start`` topic (0 in lock-step):
  a recorder started after the run began logs a warning per topic and reports the
  messages it never saw (``missing_at_start``). The counts are reported on
  ``/diagnostics`` every second, printed at the end and written to
  ``<bag>/recording_report.yaml``. A topic whose every publisher is transient local
  (latched, such as ``run_start``) is recorded transient local, as ``ros2 bag`` does.
* A bag that cannot be created (unwritable or missing parent, full disk) stops the node at
  start-up with one line and exit code 3. A write that fails mid-run (disk full) stops the
  recording with one line naming the error and the recover command, closes what it can
  and exits with code 1; the rest of the graph runs on.

Run: ``ros2 run vdc_bags recorder --ros-args -p output:=bags/run1``
"""

from __future__ import annotations

import atexit
import importlib
import re
import sys
import time
from pathlib import Path
from typing import Any

import rclpy
import yaml
from builtin_interfaces.msg import Time
from rclpy.clock import Clock, ClockType
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
from rclpy.topic_endpoint_info import TopicEndpointInfo
from rosbags.rosbag2 import StoragePlugin, Writer
from rosbags.typesys import Stores, get_types_from_msg, get_typestore

from vdc_bags.recording import (
    TopicStats,
    format_report,
    late_start_text,
    parse_rates,
    rate_for,
    report_mapping,
)
from vdc_common.ranges import POSITIVE, Range
from vdc_ros_common import diagnostics
from vdc_ros_common.node_main import EXIT_RUNTIME_FAULT, run_node
from vdc_ros_common.params import (
    ParameterError,
    RangedParameters,
    declare_realtime,
    declare_tree,
)
from vdc_ros_common.start import RUN_START, RUN_START_QOS
from vdc_ros_common.timeutil import to_ns

SUITE_RATES = ['/clock=1000', 'encoder=1000', 'pressures=1000', 'reference=1000',
               'valve_command=1000', 'controller_status=1000', 'joint_states=1000']
DEFAULTS: dict[str, Any] = {
    'output': '',
    'discovery_period': 0.2,
    'flush_period': 0.5,
    'include': '',
    'exclude': '^/(rosout|parameter_events)$',
    'expected_rates': SUITE_RATES,
}
DESCRIPTIONS = {
    'output': 'bag directory to create; empty = bags/<date-time> [path]',
    'discovery_period': 'graph polling period for new topics [s]',
    'flush_period': 'close and flush the open MCAP chunk this often: the most a SIGKILL '
                    'loses [s]',
    'include': "regular expression a topic name must match; empty = the recorder's "
               'namespace: every topic under it (every topic in /) [regex]',
    'exclude': 'regular expression of topic names to skip [regex]',
    'expected_rates': 'topic=Hz of topics with a known rate, for expected-vs-received '
                      'counts (header stamps) [topic=Hz]',
}
#: Valid ranges (``RangedParameters``).
RANGES = {'discovery_period': POSITIVE,
          'flush_period': Range(0.0, 60.0, lo_open=True, unit='s')}
REPORT = 'recording_report.yaml'
#: How often the recorder takes what its readers hold [s].
POLL_PERIOD = 0.005
#: The longest poll period: after each poll that found nothing the period doubles up to
#: this, and the first message brings it back to ``POLL_PERIOD`` (an idle recorder
#: sleeps; its readers hold ``HISTORY_DEPTH`` meanwhile) [s].
POLL_PERIOD_IDLE = 0.1
#: Messages per topic the recorder's readers hold before the oldest is dropped: 10 s of a
#: 1 kHz topic. A recorder starved of CPU by other work lagged 1.4 s behind the run here
#: (about 1400 samples), which a history of 1000 did not survive.
HISTORY_DEPTH = 10_000


def namespace_pattern(namespace: str) -> str:
    """The default ``include``: the topics of the recorder's own graph.

    In the root namespace every topic (``ros2 bag record -a``). In ``/arm1`` the topics
    under ``/arm1/``, its reports on ``/arm1/diagnostics`` included
    (``vdc_ros_common.diagnostics``): a second graph in ``/arm2`` on the same domain is not
    mixed into this bag.
    """
    if namespace.rstrip('/') == '':
        return '.*'
    return rf'^{re.escape(namespace.rstrip("/"))}/'


def say(text: str) -> None:
    """A line for the log at the end, on stderr (where ros2 launch shows a node's output).

    The launcher may be gone by then (a SIGKILLed ``ros2 launch`` closes the pipe): the
    bag is finalised already, so the line is dropped rather than the process failing.
    """
    try:
        print(text, file=sys.stderr, flush=True)
    except BrokenPipeError:
        pass


def _unused(msg: Any) -> None:
    """The readers' callback: never called, no executor spins them."""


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



def qos_for(publishers: list[TopicEndpointInfo]) -> QoSProfile:
    """The recording QoS for a topic's ``publishers`` (at least one), as ``ros2 bag`` picks it.

    Reliable unless a publisher offers only best effort (a reliable subscription would not
    match it: the real-time loop's topics). Transient local when every publisher is (a
    latched topic such as ``run_start``): the bag then holds its message whenever the
    recorder joined.
    """
    best_effort = any(p.qos_profile.reliability == ReliabilityPolicy.BEST_EFFORT
                      for p in publishers)
    latched = all(p.qos_profile.durability == DurabilityPolicy.TRANSIENT_LOCAL
                  for p in publishers)
    return QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=HISTORY_DEPTH,
                      reliability=ReliabilityPolicy.BEST_EFFORT if best_effort
                      else ReliabilityPolicy.RELIABLE,
                      durability=DurabilityPolicy.TRANSIENT_LOCAL if latched
                      else DurabilityPolicy.VOLATILE)

class RecorderNode(RangedParameters, Node):
    """Records all topics, discovered as they appear."""

    #: The node's default name (``ros2 run`` without ``-r __node:=``).
    NAME = 'recorder'

    def __init__(self) -> None:
        super().__init__(self.NAME)
        values = declare_tree(self, DEFAULTS, DESCRIPTIONS, ranges=RANGES,
                              read_only=list(DEFAULTS))
        for name, valid in RANGES.items():
            valid.check(name, values[name], ParameterError)
        self.realtime = declare_realtime(self)  # applied by run_node once built
        period = float(values['discovery_period'])
        flush = float(values['flush_period'])
        try:
            self.include = re.compile(values['include'] or namespace_pattern(
                self.get_namespace()))
            self.exclude = re.compile(values['exclude']) if values['exclude'] else None
        except re.error as exc:
            raise ParameterError(f'include/exclude: invalid regular expression: {exc}') from None
        self.rates = parse_rates(values['expected_rates'])
        output = str(values['output']) or time.strftime('bags/%Y%m%d-%H%M%S')
        self.path = Path(output)
        if self.path.exists():
            raise ParameterError(f'output = {output!r}: already exists')
        self.typestore = get_typestore(Stores.ROS2_JAZZY)
        parent = next((p for p in self.path.parents if p.exists()), None)
        if parent is not None and not parent.is_dir():
            raise OSError(f'cannot create bag {output!r}: {str(parent)!r} is not a directory')
        self.connections: dict[str, Any] = {}
        self.stats: dict[str, TopicStats] = {}
        self.skipped: set[str] = set()
        self.takers: list[tuple[Any, Any]] = []
        self.readers: Node | None = None
        self.closed = False
        self.failed: str | None = None
        self.exit_code = 0
        try:
            self.path.parent.mkdir(parents=True, exist_ok=True)
            self.writer = Writer(self.path, version=9, storage_plugin=StoragePlugin.MCAP)
            self.writer.open()
        except OSError as exc:
            raise OSError(f'cannot create bag {output!r}: {exc.strerror or exc}') from None
        # Whatever ends the process from here on (a stop during the start included), the
        # bag it opened is finalised: close() runs at exit too (it is idempotent, and the
        # node's exit, vdc_ros_common.entry.exit_now, runs the atexit functions).
        atexit.register(self.close)
        try:
            self.start(period, flush)
        except BaseException:
            # Stopped (a signal shuts the context down under us) or failed while starting:
            # the bag is open, so finalise it; it is valid with whatever it holds.
            self.close()
            raise
        self.get_logger().info(f'recording to {self.path}')

    def start(self, period: float, flush: float) -> None:
        """Subscriptions, timers and the first discovery, once the bag is open."""
        self.diagnostics = diagnostics.Diagnostics(self)
        self.run_start: int | None = None  # [ns] the run's first stamp (run_start topic)
        self.create_subscription(Time, RUN_START, self.on_run_start, RUN_START_QOS)
        # Steady clock: with use_sim_time the ROS clock stands still until /clock runs.
        steady = Clock(clock_type=ClockType.STEADY_TIME)
        # Fewer wakeups: the subscriptions live on a second node that no executor spins,
        # and every POLL_PERIOD one timer callback takes all that is ready on each of them
        # (the DDS readers hold HISTORY_DEPTH meanwhile), instead of one executor callback,
        # about 0.2 ms of Python, per message.
        # Without the process's global arguments: a ``-r __node:=`` remap (launch_ros's
        # ``name=``) would give it this node's name too, and two nodes of one name break
        # /rosout and ``ros2 node list``. Its topics are the discovered, absolute names.
        self.readers = rclpy.create_node(f'{self.get_name()}_readers',
                                         namespace=self.get_namespace(), context=self.context,
                                         use_global_arguments=False,
                                         start_parameter_services=False)
        self.poll_timer = self.create_timer(POLL_PERIOD, self.poll, clock=steady)
        self.create_timer(period, self.discover, clock=steady)
        self.create_timer(flush, self.flush, clock=steady)
        self.create_timer(1.0, self.on_summary, clock=steady)
        self.discover()

    def discover(self) -> None:
        """Subscribe to topics that appeared since the last poll."""
        for topic, types in self.get_topic_names_and_types():
            if topic in self.connections or topic in self.skipped:
                continue
            if not self.include.search(topic) or (self.exclude and self.exclude.search(topic)):
                self.skipped.add(topic)
                continue
            publishers = self.get_publishers_info_by_topic(topic)
            if not publishers:
                # Seen through a subscription only: what QoS the publishers will offer is not
                # known yet (a reliable subscription would not match a best-effort one).
                continue
            msgtype = types[0]
            try:
                self.ensure_type(msgtype)
                cls = message_class(msgtype)
            except (ImportError, AttributeError, OSError, LookupError, ValueError) as exc:
                self.get_logger().warning(f'not recording {topic} ({msgtype}): {exc}')
                self.skipped.add(topic)
                continue
            try:
                self.connections[topic] = self.writer.add_connection(
                    topic, msgtype, typestore=self.typestore)
            except OSError as exc:
                self.fail(exc)
                return
            self.stats[topic] = TopicStats(rate=rate_for(topic, self.rates),
                                           start=self.run_start)
            # On the reader node, which no executor spins: ``take`` drains it (``poll``).
            sub = self.readers.create_subscription(cls, topic, _unused,
                                                   qos_for(publishers), raw=True)
            self.takers.append((sub, self.writer_for(topic)))
            self.get_logger().info(f'recording {topic} [{msgtype}]')

    def ensure_type(self, msgtype: str) -> None:
        """Register ``msgtype`` (and what it uses) in the type store if it is not there."""
        if msgtype in self.typestore.types:
            return
        types = get_types_from_msg(msg_definition(msgtype), msgtype)
        self.typestore.register(types)

    def on_run_start(self, msg: Time) -> None:
        """The run's first stamp: expected counts start there, late topics are named."""
        if self.run_start is not None:
            return
        self.run_start = to_ns(msg)
        self.get_logger().info(f'run started at stamp {self.run_start / 1e9:.9f} s')
        for topic, stats in self.stats.items():
            stats.start = self.run_start
            self.report_late(topic, stats)

    def report_late(self, topic: str, stats: TopicStats) -> None:
        """Warn (log and /diagnostics) when a topic's recording began after the run."""
        text = late_start_text(topic, stats)
        if text is not None:
            self.get_logger().warning(text)
            self.diagnostics.publish(diagnostics.WARN, text, self.counters())

    def writer_for(self, topic: str) -> Any:
        """Callback writing one topic's serialized messages, logged at ``now`` [ns]."""
        connection = self.connections[topic]
        stats = self.stats[topic]

        def write(data: bytes, now: int) -> None:
            if not stats.add(data):
                return  # a re-sent tick: in the bag already (vdc_bags.recording)
            if stats.received == 1 and stats.start is not None:
                self.report_late(topic, stats)
            if self.closed or self.failed:
                return
            try:
                self.writer.write(connection, now, data)
            except OSError as exc:
                self.fail(exc)
                return
            stats.written += 1

        return write

    def poll(self) -> None:
        """Take and write every message that is ready, topic by topic.

        One clock reading per poll is every message's log time: they are all taken within
        this call, and the clock's own resolution for them is the poll period anyway.
        """
        now = self.get_clock().now().nanoseconds
        took = False
        for sub, write in self.takers:
            with sub.handle:
                while True:
                    taken = sub.handle.take_message(sub.msg_type, True)
                    if taken is None:
                        break
                    took = True
                    write(taken[0], now)
        period = self.poll_timer.timer_period_ns
        wanted = (int(POLL_PERIOD * 1e9) if took else
                  min(2 * period, int(POLL_PERIOD_IDLE * 1e9)))
        if wanted != period:
            self.poll_timer.timer_period_ns = wanted

    def flush(self) -> None:
        """Close the open MCAP chunk and flush it to disk (bounds what a SIGKILL loses).

        Uses the chunk API of rosbags' MCAP storage (pinned in requirements-ros.txt); with
        another storage the periodic flush is skipped.
        """
        storage = getattr(self.writer, 'storage', None)
        chunk = getattr(storage, 'chunk', None)
        if self.closed or self.failed or chunk is None or not chunk.msgs:
            return
        try:
            storage.close_chunk()
            storage.bio.flush()
        except OSError as exc:
            self.fail(exc)

    def fail(self, exc: OSError) -> None:
        """A write failed (disk full, file too large): stop recording, say so, shut down."""
        if self.failed:
            return
        self.failed = f'{exc.strerror or exc} (errno {exc.errno})'
        written = sum(s.written for s in self.stats.values())
        text = (f'write to {self.path} failed: {self.failed}; recording stopped after '
                f'{written} messages. Recover what was written with: '
                f'python -m vdc_bags.recover {self.path}')
        self.get_logger().error(text)
        self.diagnostics.publish(diagnostics.ERROR, text, self.counters())
        self.exit_code = EXIT_RUNTIME_FAULT
        rclpy.try_shutdown()

    def counters(self) -> dict[str, object]:
        """Diagnostic values: per topic received/expected/missing."""
        out: dict[str, object] = {}
        for topic, s in sorted(self.stats.items()):
            out[f'{topic} received [-]'] = s.received
            if s.expected is not None:
                out[f'{topic} expected [-]'] = s.expected
                out[f'{topic} missing [-]'] = s.missing
        return out

    def on_summary(self) -> None:
        """Once a second: the counts on /diagnostics (WARN when messages are missing)."""
        missing = sum(max(0, s.missing or 0) for s in self.stats.values())
        level = diagnostics.ERROR if self.failed else (
            diagnostics.WARN if missing else diagnostics.OK)
        self.diagnostics.publish(level, self.failed or (
            f'{missing} messages missing' if missing else 'recording'), self.counters())

    def close(self) -> None:
        """Finalise the bag (metadata.yaml, MCAP summary) and report the counts."""
        if self.closed:
            return
        self.closed = True
        if not self.failed and self.readers is not None:
            try:
                self.poll()  # what arrived since the last poll
            except Exception:  # rclpy's RCLError (not public): the context is gone
                pass  # stopped while starting: the readers went with the context
        try:
            self.writer.close()
        except OSError as exc:
            self.failed = self.failed or f'{exc.strerror or exc} (errno {exc.errno})'
            say(f'[recorder] could not finalise {self.path}: {exc}; run python -m '
                f'vdc_bags.recover {self.path}')
        total = sum(s.written for s in self.stats.values())
        try:
            (self.path / REPORT).write_text(yaml.safe_dump(
                {'failed': self.failed, 'topics': report_mapping(self.stats)}, sort_keys=False))
        except OSError:
            pass  # the table below still reaches the log
        self.takers.clear()
        if self.readers is not None:
            try:
                self.readers.destroy_node()
            except Exception:  # rclpy's RCLError (not public): the context is gone
                pass  # (as above)
        state = 'FAILED: ' + self.failed if self.failed else 'closed'
        say(f'[recorder] {state} {self.path}: {total} messages\n{format_report(self.stats)}')


def main(args: list[str] | None = None) -> int:
    """Entry point of ``ros2 run vdc_bags recorder``."""
    return run_node(RecorderNode, args)


if __name__ == '__main__':
    raise SystemExit(main())
