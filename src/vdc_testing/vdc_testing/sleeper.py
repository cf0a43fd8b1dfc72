"""The platform's own timing floor: a thread that only sleeps to 1 ms deadlines (no ROS).

What cyclictest measures (``cyclictest -m -Sp90 -i1000``), in Python, so that a benchmark
can set the loop's figures beside the figures of a loop that does nothing at all: one
thread, optionally at SCHED_FIFO, sleeps to absolute deadlines on the monotonic clock every
``period`` and records when it woke. Its period between wakeups has the same meaning as
the control loop's period in ``bench/bench_realtime.py``; whatever this thread misses (a
hypervisor descheduling the virtual CPU, a kernel section with preemption off, a timer
interrupt late), no application can meet. Python's own cost per wakeup is about 20 us here,
small against the millisecond figures it is read against. With ``spin`` > 0 it sleeps to
``spin`` before each deadline and busy-waits the rest, as the plant's executor does with
``realtime.spin_margin``: what is left is what the wakeup from idle did not cause.

Use it from Python (``measure``) or from a shell, where it prints one JSON line::

    python -m vdc_testing.sleeper --seconds 20 --priority 99 [--spin 0.0003] [--cpu-latency 0]
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import time
from collections.abc import Sequence
from dataclasses import asdict, dataclass

import numpy as np

from vdc_common.realtime import hold_cpu_latency
from vdc_common.units import NS_PER_S


class SleeperError(ValueError):
    """A sleeper setting that is not valid."""


@dataclass(frozen=True)
class SleeperStats:
    """Wakeups of one run.

    Attributes:
        samples: wakeups recorded [-].
        period_p50: median interval between wakeups [s].
        period_p99: 99th percentile of that interval [s].
        period_max: its largest value [s].
        late_p99: 99th percentile of wakeup minus deadline [s].
        late_max: largest wakeup minus deadline [s].
        over_3ms: intervals longer than 3 ms (the real-time loop's bound on its period) [-].
    """

    samples: int
    period_p50: float
    period_p99: float
    period_max: float
    late_p99: float
    late_max: float
    over_3ms: int


def stats(deadlines_ns: np.ndarray, wakeups_ns: np.ndarray) -> SleeperStats:
    """Statistics of wakeups against their deadlines (both [ns], one entry per period).

    Raises:
        SleeperError: for fewer than two wakeups or arrays of different lengths.
    """
    if len(deadlines_ns) != len(wakeups_ns) or len(wakeups_ns) < 2:
        raise SleeperError('need two or more wakeups, one per deadline')
    period = np.diff(wakeups_ns) / NS_PER_S
    late = (wakeups_ns - deadlines_ns) / NS_PER_S
    return SleeperStats(samples=len(wakeups_ns), period_p50=float(np.percentile(period, 50)),
                        period_p99=float(np.percentile(period, 99)),
                        period_max=float(period.max()), late_p99=float(np.percentile(late, 99)),
                        late_max=float(late.max()), over_3ms=int((period > 3e-3).sum()))


def measure(seconds: float, period: float = 1e-3, priority: int = 0,
            spin: float = 0.0) -> SleeperStats:
    """Sleep to each deadline for ``seconds`` in this thread; SCHED_FIFO ``priority`` if > 0.

    A deadline already past when the thread wakes is not skipped: the next wakeup is then
    immediate, as a control loop that must run every period would be. ``spin`` [s]: sleep
    only to that long before each deadline and busy-wait the rest.

    Raises:
        SleeperError: for a non-positive duration or period, a priority outside 0..99, or
            a spin outside [0, period].
        OSError: when the system refuses SCHED_FIFO (no CAP_SYS_NICE or rtprio limit).
    """
    if not seconds > 0.0 or not period > 0.0:
        raise SleeperError(f'seconds = {seconds}, period = {period}: both must be > 0')
    if not 0 <= priority <= 99:
        raise SleeperError(f'priority = {priority}: must be 0 (normal) or 1..99 (SCHED_FIFO)')
    if not 0.0 <= spin <= period:
        raise SleeperError(f'spin = {spin}: must be in [0, period = {period}]')
    if priority:
        os.sched_setscheduler(0, os.SCHED_FIFO, os.sched_param(priority))
    step = int(round(period * NS_PER_S))
    margin = int(round(spin * NS_PER_S))
    count = int(seconds / period)
    deadlines = np.empty(count, dtype=np.int64)
    wakeups = np.empty(count, dtype=np.int64)  # preallocated: no allocation in the loop
    deadline = time.monotonic_ns() + step
    for k in range(count):
        now = time.monotonic_ns()
        if deadline - margin > now:
            time.sleep((deadline - margin - now) / NS_PER_S)
        while margin and time.monotonic_ns() < deadline:
            pass
        wakeups[k] = time.monotonic_ns()
        deadlines[k] = deadline
        deadline += step
    return stats(deadlines, wakeups)


def main(argv: Sequence[str] | None = None) -> int:
    """Command-line entry point: one run, its ``SleeperStats`` as a JSON line."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--seconds', type=float, default=20.0, help='length of the run [s]')
    parser.add_argument('--period', type=float, default=1e-3, help='sleep period [s]')
    parser.add_argument('--priority', type=int, default=0,
                        help='SCHED_FIFO priority, 0 = the normal scheduler')
    parser.add_argument('--spin', type=float, default=0.0,
                        help='busy-wait this long before each deadline instead of sleeping [s]')
    parser.add_argument('--cpu-latency', type=int, default=-1,
                        help='hold /dev/cpu_dma_latency at this limit during the run, as the '
                        'nodes realtime.cpu_latency does; -1 = leave it [us]')
    args = parser.parse_args(argv)
    if args.cpu_latency >= 0:
        line = hold_cpu_latency(args.cpu_latency)
        if 'refused' in line:
            print(f'sleeper: {line}', file=sys.stderr)
            return 1
    try:
        result = measure(args.seconds, args.period, args.priority, args.spin)
    except SleeperError as exc:
        parser.error(str(exc))
    except OSError as exc:
        print(f'sleeper: SCHED_FIFO {args.priority} refused: {exc.strerror}', file=sys.stderr)
        return 1
    print(json.dumps(asdict(result)), flush=True)
    return 0


if __name__ == '__main__':
    sys.exit(main())
