"""The test process plays real-time parts of the rig: it runs them at SCHED_FIFO too.

Where a test plays the I/O board (``FakeTarget``, 1 kHz samples) or the controller (a probe
streaming 1 kHz commands) in its own process, its threads compete with the background load
at normal priority, while the bridge under test runs at the rig's SCHED_FIFO 50
(``config/realtime.yaml``). Under the load the test's 1 kHz streams then came out at a
fraction of that rate and its receive times late by milliseconds, and the test
failed for its own timing, not the bridge's. On a rig the board is hardware and the
controller a SCHED_FIFO process: neither is slowed down by the PC's load. ``rig_priority``
gives the test process the same footing, below the loop nodes (they keep precedence on the
two cores) and above everything at normal priority.
"""

from __future__ import annotations

import os
from collections.abc import Iterator
from contextlib import contextmanager

from vdc_common import realtime

#: SCHED_FIFO priority of a test process playing the board or the controller [-]: below
#: the loop nodes' 50 (config/realtime.yaml), above the normal-priority load.
HARNESS_PRIORITY = 40


def _policy(tid: int) -> tuple[int, int] | None:
    """(policy, priority) of thread ``tid``, or None if it has ended."""
    try:
        return os.sched_getscheduler(tid), os.sched_getparam(tid).sched_priority
    except OSError:
        return None


@contextmanager
def rig_priority(priority: int = HARNESS_PRIORITY) -> Iterator[bool]:
    """Run every thread of this process at SCHED_FIFO ``priority`` within the block.

    Threads started in the block (a probe's DDS threads, a stream) inherit it. After the
    block each thread is set back: the ones that were there before to their policy, the
    others to SCHED_OTHER.

    Yields:
        Whether the priority was applied (False without CAP_SYS_NICE or an rtprio limit;
        the block then runs at normal priority).
    """
    before = {tid: p for tid in realtime.threads() if (p := _policy(tid)) is not None}
    applied = True
    try:
        for tid in before:
            os.sched_setscheduler(tid, os.SCHED_FIFO, os.sched_param(priority))
    except OSError:
        applied = False
    try:
        yield applied
    finally:
        for tid in realtime.threads():
            policy, prio = before.get(tid, (os.SCHED_OTHER, 0))
            try:
                os.sched_setscheduler(tid, policy, os.sched_param(prio))
            except OSError:  # the thread ended meanwhile
                pass
