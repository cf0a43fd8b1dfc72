"""The lock-step start gate and the re-send of an unanswered tick (no ROS).

The node that starts a run (the plant, the bridge) sends tick 0 once the graph can answer
it: the *controller* is there (a node publishing ``valve_command``, matched with the
starting node's subscription, that subscribes ``encoder``, ``pressures`` and
``reference``), the *trajectory* is there (a node publishing ``reference`` that subscribes
``/clock``), and the configured subscriber counts (``required_subscribers``: the
recorder, for one) are met. Any subscriber is not enough: a ``ros2 topic echo`` on the
encoder satisfied the counts before the controller existed, and tick 0 went to nobody
What the graph still lacks is named (``StartGate.waiting_report``).

Discovery is not atomic: an endpoint seen once may not yet be matched by every peer. The
gate therefore opens only after its condition has held without a break for ``hold``
seconds, and ``Resend`` sends a tick again (the same messages) when it stays unanswered,
so a message lost to a half-finished match cannot stall the run. Time is passed in (a
monotonic clock in the nodes); the graph is read through the ``GraphView`` protocol.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass
from typing import Protocol


class GraphView(Protocol):
    """What the starting node sees of the graph (a ROS adapter implements it)."""

    def publishers(self, topic: str) -> Sequence[str]:
        """Names of the nodes publishing ``topic``."""

    def subscribers(self, topic: str) -> Sequence[str]:
        """Names of the nodes subscribing ``topic``."""

    def subscriber_count(self, topic: str) -> int:
        """Subscriptions on ``topic``: matched with our publisher if we publish it."""

    def matched_publishers(self, topic: str) -> int:
        """Publishers matched with our own subscription on ``topic``."""


@dataclass(frozen=True)
class Role:
    """A node the run cannot start without, known by its endpoints.

    Attributes:
        name: what the log calls it (``controller``).
        publishes: the topic it publishes.
        subscribes: the topics the same node must subscribe.
        matched: its publisher must be matched with the starting node's subscription.
    """

    name: str
    publishes: str
    subscribes: tuple[str, ...] = ()
    matched: bool = False

    def missing(self, graph: GraphView) -> list[str]:
        """What of this role the graph lacks (empty when a node fills it)."""
        nodes = list(graph.publishers(self.publishes))
        if not nodes:
            return [f'{self.name} ({self.publishes} publisher)']
        # The publisher closest to the role (fewest subscriptions missing) is the one named.
        best = min(([t for t in self.subscribes if node not in graph.subscribers(t)]
                    for node in nodes), key=len)
        out = [f'{self.name}: subscription on {", ".join(best)}'] if best else []
        if self.matched and graph.matched_publishers(self.publishes) < 1:
            out.append(f'{self.name}: {self.publishes} publisher matched with ours')
        return out


#: The nodes a lock-step tick needs: the controller answers it, the trajectory provides its
#: reference (on the tick's /clock).
LOCKSTEP_ROLES = (
    Role('controller', 'valve_command', ('encoder', 'pressures', 'reference'), matched=True),
    Role('trajectory', 'reference', ('/clock',)),
)


def realtime_required(required: Mapping[str, int]) -> dict[str, int]:
    """The subscriber counts a real-time run waits for: ``required`` without /clock's.

    There is no /clock in real time; every other count (the controller's and the
    recorder's subscriptions) applies as in lock-step, so a recorder started first records
    from the first sample on (every sample in the bag). No role is waited for: a
    real-time loop runs with whoever is there (the valve's dead-man holds 0 V until
    commands come), and a simulator alone (a latency benchmark) runs with its counts.
    """
    return {topic: n for topic, n in required.items() if topic.rsplit('/', 1)[-1] != 'clock'}


class StartGate:
    """Opens when its condition has been true for ``hold`` seconds in a row; then stays open.

    The condition is either passed in (``update``) or read from the graph (``check``):
    every role of ``roles`` filled and every ``required`` subscriber count met.

    Args:
        hold: how long the condition must hold [s] (0.5 s in the nodes).
        roles: nodes that must be in the graph (``LOCKSTEP_ROLES`` for a lock-step run).
        required: subscriber counts per topic (``required_subscribers``).
        report_period: ``waiting_report`` says what is missing at most this often [s].
    """

    def __init__(self, hold: float = 0.5, roles: Iterable[Role] = (),
                 required: Mapping[str, int] | None = None,
                 report_period: float = 1.0) -> None:
        if not (math.isfinite(hold) and hold >= 0.0):
            raise ValueError(f'start gate hold = {hold!r}: must be finite and >= 0')
        self.hold = hold
        self.roles = tuple(roles)
        self.required = dict(required or {})
        self.report_period = report_period
        self.opened = False
        self.waiting: list[str] = []
        self._since: float | None = None
        self._reported: float | None = None

    def update(self, ready: bool, now: float) -> bool:
        """Feed the condition at ``now`` [s]; True once the gate is open."""
        if self.opened:
            return True
        if not ready:
            self._since = None
            return False
        if self._since is None:
            self._since = now
        self.opened = now - self._since >= self.hold
        return self.opened

    def missing(self, graph: GraphView) -> list[str]:
        """Everything the graph lacks for the start, in words (empty when ready)."""
        out = [text for role in self.roles for text in role.missing(graph)]
        for topic, count in self.required.items():
            have = graph.subscriber_count(topic)
            if have < count:
                out.append(f'{topic}: {have} of {count} subscribers')
        return out

    def check(self, graph: GraphView, now: float) -> bool:
        """Read the condition from ``graph`` at ``now`` [s]; True once the gate is open."""
        if self.opened:
            return True
        self.waiting = self.missing(graph)
        return self.update(not self.waiting, now)

    def waiting_report(self, now: float) -> str | None:
        """``waiting for: ...`` after the last ``check``, at most once per report period.

        None while the gate is open, nothing is missing (the hold is running) or the last
        report is younger than ``report_period``.
        """
        if self.opened or not self.waiting:
            return None
        if self._reported is not None and now - self._reported < self.report_period:
            return None
        self._reported = now
        return 'waiting for: ' + ', '.join(self.waiting)


class Resend:
    """When to send an unanswered tick again: ``timeout`` after it went out, then every timeout.

    Args:
        timeout: how long a tick may stay unanswered [s]. A tick takes a few ms; a re-send
            is for a message lost to a half-finished discovery, not for a slow answer.
    """

    def __init__(self, timeout: float = 1.0) -> None:
        if not (math.isfinite(timeout) and timeout > 0.0):
            raise ValueError(f'resend timeout = {timeout!r}: must be finite and > 0')
        self.timeout = timeout
        self.count = 0
        self._sent: float | None = None

    def sent(self, now: float) -> None:
        """A new tick went out at ``now`` [s]."""
        self._sent = now

    def answered(self) -> None:
        """The tick was answered: nothing to send again."""
        self._sent = None

    def due(self, now: float) -> bool:
        """True (and counted) when the tick out is ``timeout`` old: send it again now."""
        if self._sent is None or now - self._sent < self.timeout:
            return False
        self._sent = now
        self.count += 1
        return True
