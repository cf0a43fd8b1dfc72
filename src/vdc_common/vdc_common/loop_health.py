"""How well a real-time loop's I/O end is answered: ticks due, late, answered (no clock here).

The I/O end of the loop (the simulated plant, or a bridge) sends a sample every period T
and expects the controller's command for that sample (the command carries the sample's
stamp) before it sends the next one. ``LoopHealth`` counts, from what the caller passes in:

* **due** ticks: the ticks sent, plus the periods the tick itself missed (an interval of
  n T between two ticks is n - 1 missed periods: the loop's own thread was late);
* **answered** ticks: a command with the stamp of the newest sample came before the next
  sample went out;
* per window (``window``, e.g. once a second): the same counts since the previous window,
  and whether the loop met ``goal`` (answered / due).

The caller reports a window that misses the goal (``vdc_ros_common.diagnostics``), and
``check``, asked every tick, says as soon as a window can no longer meet it: a loop that
falls behind says so within a few ticks instead of only running slower.
"""

from __future__ import annotations

from dataclasses import dataclass

#: The share of due ticks a loop must answer [-].
ANSWER_GOAL = 0.99


@dataclass(frozen=True)
class Window:
    """The counts of one window.

    Attributes:
        seconds: the window's length [s].
        due: ticks due in it (sent + missed) [-].
        answered: ticks answered in time [-].
        missed: periods without a tick (the loop's thread late) [-].
        goal: the share to meet [-].
    """

    seconds: float
    due: int
    answered: int
    missed: int
    goal: float = ANSWER_GOAL

    @property
    def met(self) -> bool:
        """At least ``goal`` of the due ticks answered (a window with none due meets it)."""
        return self.answered >= self.goal * self.due

    def text(self) -> str:
        """One line for the log and /diagnostics."""
        return (f'loop behind: {self.answered} of {self.due} due ticks answered since the '
                f'last summary, {self.seconds:.1f} s ago ({self.missed} periods without a '
                f'tick: this loop late; goal {self.goal:.0%})')


class LoopHealth:
    """Counters of the ticks of one loop (module docstring)."""

    def __init__(self, period: float, goal: float = ANSWER_GOAL) -> None:
        """Args: period: the loop's period T [s]; goal: the share of ticks to answer [-]."""
        if not period > 0.0:
            raise ValueError(f'period = {period!r}: must be > 0')
        self.period = period
        self.goal = goal
        self.sent = 0
        self.answered = 0
        self.missed = 0
        self._awaiting: int | None = None
        self._answered_now = False
        self._last: tuple[float, int, int, int] | None = None  # window start: t, due, ok, missed
        self._reported = False  # ``check`` found the goal out of reach in this window

    @property
    def due(self) -> int:
        """Ticks due so far: sent plus missed [-]."""
        return self.sent + self.missed

    @property
    def unanswered(self) -> int:
        """Due ticks not answered in time so far (the newest, still open, excluded) [-]."""
        return max(0, self.due - self.answered - (0 if self._answered_now else
                                                  int(self._awaiting is not None)))

    def interval(self, elapsed: float) -> None:
        """``elapsed`` [s] passed since the previous tick: count the periods it skipped."""
        periods = int(elapsed / self.period + 0.5)
        if periods > 1:
            self.missed += periods - 1

    def sample_sent(self, stamp: int) -> None:
        """A sample with ``stamp`` went out; it is the one an answer must carry now."""
        self.sent += 1
        self._awaiting = stamp
        self._answered_now = False

    def command(self, stamp: int) -> bool:
        """A command with ``stamp`` came; True if it answers the newest sample (first time)."""
        if stamp != self._awaiting or self._answered_now:
            return False
        self._answered_now = True
        self.answered += 1
        return True

    def check(self, now: float, length: float = 1.0) -> Window | None:
        """Per tick: the window so far, the first time in it that the goal is out of reach.

        That is once more than ``1 - goal`` of a whole window's ticks (``length`` / T) went
        unanswered: the caller reports it then, within a few ticks of the loop falling
        behind, instead of at the window's end. None otherwise (and before ``window``
        started one).
        """
        last = self._last
        if last is None or self._reported:
            return None
        t0, due0, ok0, missed0 = last
        open_tick = int(self._awaiting is not None and not self._answered_now)
        due = self.due - due0 - open_tick
        if due - (self.answered - ok0) <= (1.0 - self.goal) * length / self.period:
            return None
        self._reported = True
        return Window(now - t0, due, self.answered - ok0, self.missed - missed0, self.goal)

    def window(self, now: float) -> Window | None:
        """The counts since the previous call (None on the first call, which starts one)."""
        last, self._last = self._last, (now, self.due, self.answered, self.missed)
        if last is None:
            return None
        t0, due0, ok0, missed0 = last
        # The newest sample may still be answered: it belongs to the next window.
        open_tick = int(self._awaiting is not None and not self._answered_now)
        due = self.due - due0 - open_tick
        self._last = (now, self.due - open_tick, self.answered, self.missed)
        self._reported = False
        return Window(now - t0, max(0, due), self.answered - ok0, self.missed - missed0,
                      self.goal)
