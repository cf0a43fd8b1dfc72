"""Per-topic bookkeeping of a recording: received versus expected counts, gaps, repeats.

No ROS here. The recorder hands each serialized message to ``TopicStats.add``; for topics
whose rate is known (``expected_rates``), the stamp of the message's header (the first
field of every stamped message, and of rosgraph_msgs/Clock) gives the expected count from
the run's start::

    expected = round((last_stamp - start) * rate) + 1,  start = min(run_start, first_stamp)

``run_start`` is the run's first stamp as the node that starts the run announces it
(``vdc_ros_common.start``: 0 in lock-step, the first sample's stamp in real time), so a
recorder that started late counts what it never saw (``missing_at_start``) instead of
reporting nothing missing. Without an announcement (no plant or bridge in the graph) the
count starts at the first stamp received. A message lost anywhere between the start and
the last one shows as ``missing``, and a silent stretch longer than 1.5 periods counts as
one ``gap``. Stamps that do not advance count as ``repeated`` (duplicates or reordering).

A message of a known-rate topic that is byte-identical to one of the last ``RECENT`` on
that topic is a re-send: the lock-step plant sends a tick left unanswered for 1 s again,
the same messages (``vdc_common.start_gate.Resend``), and the trajectory and the
controller repeat theirs for it. It is counted as ``resent`` and not written, so that a
bag holds each tick once and a run with a re-send records the same bag as one without.
Two distinct samples of a 1 kHz topic are never byte-identical: their stamps differ.
"""

from __future__ import annotations

import struct
from collections import deque
from collections.abc import Iterable, Mapping
from dataclasses import dataclass, field

from vdc_common.units import NS_PER_S

CDR_HEADER = 4  # encapsulation kind (2 bytes) + options (2 bytes)
#: Messages per topic a re-send is compared with: a re-sent tick repeats at most the
#: references of its lookahead (``trajectory_gen``: 1 by default) [-].
RECENT = 16


class RecordingError(ValueError):
    """A recorder setting is invalid."""


def parse_rates(entries: Iterable[str]) -> dict[str, float]:
    """``['encoder=1000', ...]`` -> ``{'encoder': 1000.0}`` [Hz].

    Raises:
        RecordingError: for an entry that is not ``topic=rate`` with rate > 0.
    """
    rates: dict[str, float] = {}
    for entry in entries:
        topic, sep, rate = str(entry).partition('=')
        try:
            value = float(rate)
        except ValueError:
            value = float('nan')
        if not sep or not topic.strip() or not value > 0.0:
            raise RecordingError(f'expected_rates entry {entry!r}: expected topic=rate with '
                                 'rate > 0 [Hz]')
        rates[topic.strip().strip('/')] = value
    return rates


def rate_for(topic: str, rates: Mapping[str, float]) -> float | None:
    """The rate of ``topic`` [Hz], matched on its full name or its last name component."""
    name = topic.strip('/')
    if name in rates:
        return rates[name]
    return rates.get(name.rsplit('/', 1)[-1])


def cdr_stamp(data: bytes | memoryview) -> int:
    """The builtin_interfaces/Time at the start of a CDR message [ns].

    Raises:
        ValueError: if the buffer is too short to hold one.
    """
    if len(data) < CDR_HEADER + 8:
        raise ValueError('message too short for a stamp')
    little = data[1] == 1
    sec, nanosec = struct.unpack_from('<iI' if little else '>iI', data, CDR_HEADER)
    return sec * NS_PER_S + nanosec


@dataclass
class TopicStats:
    """Counts of one recorded topic.

    Attributes:
        rate: expected rate [Hz], or None if unknown.
        received: messages received.
        written: messages written to the bag.
        first, last: lowest and highest stamp seen [ns].
        gaps: silent stretches longer than 1.5 periods [-].
        repeated: messages whose stamp did not advance [-].
        resent: re-sent messages, not written (byte-identical to one of the last
            ``RECENT``; known-rate topics only) [-].
        start: the run's first stamp [ns] (``run_start``), or None if not announced.
    """

    rate: float | None = None
    received: int = 0
    written: int = 0
    first: int | None = None
    last: int | None = None
    gaps: int = 0
    repeated: int = 0
    start: int | None = None
    resent: int = 0
    recent: deque[bytes] = field(default_factory=lambda: deque(maxlen=RECENT), repr=False)

    def add(self, data: bytes | memoryview) -> bool:
        """Account one received message (its stamp only matters if the rate is known).

        Returns:
            False for a re-send (counted in ``resent``): the caller does not write it.
        """
        self.received += 1
        if self.rate is None:
            return True
        key = bytes(data)
        if key in self.recent:
            self.resent += 1
            return False
        self.recent.append(key)
        try:
            stamp = cdr_stamp(data)
        except ValueError:
            return True
        newest = self.last  # the highest stamp before this one
        if newest is not None:
            if stamp <= newest:
                self.repeated += 1
            elif stamp - newest > 1.5 * NS_PER_S / self.rate:
                self.gaps += 1
        self.first = stamp if self.first is None else min(self.first, stamp)
        self.last = stamp if self.last is None else max(self.last, stamp)
        return True

    @property
    def origin(self) -> int | None:
        """Where the count starts [ns]: the run's start, or the first stamp if earlier."""
        if self.first is None:
            return None
        return self.first if self.start is None else min(self.start, self.first)

    @property
    def expected(self) -> int | None:
        """Messages the rate implies over [origin, last] stamp, or None without a rate."""
        origin = self.origin
        if self.rate is None or origin is None or self.last is None:
            return None
        return int(round((self.last - origin) * self.rate / NS_PER_S)) + 1

    @property
    def missing_at_start(self) -> int | None:
        """Messages the rate implies before the first one received, or None without a rate.

        Nonzero when the recording began after the run did (a recorder started late, or
        subscribed late): those messages are not in the bag.
        """
        origin = self.origin
        if self.rate is None or origin is None or self.first is None:
            return None
        return int(round((self.first - origin) * self.rate / NS_PER_S))

    @property
    def missing(self) -> int | None:
        """Expected minus (received - resent - repeated), or None without a rate."""
        expected = self.expected
        return None if expected is None else expected - (
            self.received - self.resent - self.repeated)


def format_report(stats: Mapping[str, TopicStats]) -> str:
    """A markdown table of every topic's counts."""
    lines = ['| topic | rate [Hz] | received | written | expected | missing | gaps | repeated '
             '| re-sent | missing at start |',
             '|---|---|---|---|---|---|---|---|---|---|']
    for topic, s in sorted(stats.items()):
        def cell(value: object) -> str:
            return '-' if value is None else str(value)
        lines.append(f'| {topic} | {cell(s.rate and f"{s.rate:g}")} | {s.received} | '
                     f'{s.written} | {cell(s.expected)} | {cell(s.missing)} | '
                     f'{s.gaps if s.rate else "-"} | {s.repeated if s.rate else "-"} | '
                     f'{s.resent if s.rate else "-"} | {cell(s.missing_at_start)} |')
    return '\n'.join(lines)


def report_mapping(stats: Mapping[str, TopicStats]) -> dict[str, dict[str, object]]:
    """The counts as plain data (for YAML)."""
    return {topic: {'rate_hz': s.rate, 'received': s.received, 'written': s.written,
                    'expected': s.expected, 'missing': s.missing, 'gaps': s.gaps,
                    'repeated': s.repeated, 'resent': s.resent, 'run_start': s.start,
                    'missing_at_start': s.missing_at_start}
            for topic, s in sorted(stats.items())}


def late_start_text(topic: str, stats: TopicStats) -> str | None:
    """The log line for a topic whose recording began after the run, or None."""
    late = stats.missing_at_start
    if not late or stats.first is None or stats.origin is None:
        return None
    return (f'{topic}: recording began {(stats.first - stats.origin) / NS_PER_S:.3f} s after '
            f'the run started: its first {late} messages are missing from the bag')
