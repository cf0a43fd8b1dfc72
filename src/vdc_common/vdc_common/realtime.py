"""Real-time settings of a process: SCHED_FIFO, affinity, mlockall, gc.freeze, CPU latency.

The levers ros2_control's controller manager gives its 1 kHz loop (``thread_priority``,
``cpu_affinity``, ``lock_memory``), for the suite's loop processes (plant or bridge and
controller), plus Python's own: ``gc.freeze()`` after start-up, so that the collector no
longer walks the objects created while loading. And what cyclictest does by default: hold
``/dev/cpu_dma_latency`` (Linux PM QoS) at a limit, so that idle CPUs do not enter an idle
state slower to leave than that; at 0 they poll (on this virtual machine the haltpoll
driver then keeps the virtual CPU running instead of halting it, and a wakeup no longer
waits for the host to resume it).

Applied to every thread of the process (``/proc/self/task``), the DDS threads included,
after the node is built. A setting the system refuses (no CAP_SYS_NICE or rtprio limit, a
CPU the process may not use, a memlock limit) is reported, one line each, and the process
runs on without it. Measured (``bench/bench_realtime.py``): under a normal-priority load on
both cores, SCHED_FIFO 50 for plant and controller holds the loop at 1010 Hz (p50) against
350 Hz without.
"""

from __future__ import annotations

import ctypes
import ctypes.util
import gc
import os
import resource
import struct
from dataclasses import dataclass
from pathlib import Path

#: The executors a node can spin in: rclpy's ``SingleThreadedExecutor`` (``single``), its
#: ``EventsExecutor`` (``events``, C++, one callback per ready entity, no wait-set rebuild
#: per wakeup) and the suite's ``vdc_ros_common.lean_executor.LeanExecutor`` (``lean``:
#: rclpy's single-threaded semantics over a cached wait set, callbacks called directly).
#: ``vdc_ros_common.node_main.spin`` runs them.
EXECUTORS = ('single', 'events', 'lean')

#: SCHED_FIFO priorities Linux allows [-].
PRIORITY_MIN, PRIORITY_MAX = 1, 99
#: Nice values of the normal scheduler [-].
NICE_MIN, NICE_MAX = -20, 19
#: The longest poll before a timer the lean executor allows [s]: one 1 kHz period.
SPIN_MARGIN_MAX = 1e-3
_MCL_CURRENT, _MCL_FUTURE = 1, 2
#: Linux's PM QoS request for the CPUs' wakeup latency: the limit holds while it is open.
CPU_LATENCY_DEVICE = Path('/dev/cpu_dma_latency')
#: The largest CPU latency limit accepted [us] (1 s).
CPU_LATENCY_MAX = 1_000_000
_held: list[int] = []  # the open PM QoS requests: kept until the process exits


class RealtimeError(ValueError):
    """A real-time setting that is not valid (not one the system refused)."""


@dataclass(frozen=True)
class RealtimeConfig:
    """What to apply; the defaults change no scheduling, affinity or memory setting.

    Attributes:
        priority: SCHED_FIFO priority 1..99 for every thread; 0 = the normal scheduler [-].
        nice: with ``priority`` 0, the nice value of every thread, -20..19 (lower runs
            first; 0 changes nothing). For a node that must stay ahead of a normal-priority
            load without starving it: Linux 6.12+ gives starved normal tasks 50 ms a second
            through its fair server, which then preempts every SCHED_FIFO thread
            (docs/realtime.md).
        cpus: CPUs the process runs on, e.g. (1,); empty = any [-].
        lock_memory: ``mlockall`` (current and future pages), raising RLIMIT_MEMLOCK first
            when allowed: no page fault in the loop.
        freeze_gc: ``gc.collect()`` then ``gc.freeze()``: start-up objects leave the
            collector's generations.
        executor: the rclpy executor the node spins in, one of ``EXECUTORS``.
        spin_margin: with the ``lean`` executor, how long before each wall-clock timer the
            node's thread stops sleeping and polls up to it, 0..``SPIN_MARGIN_MAX``; the
            timer's callback then starts on time instead of after the timer interrupt and
            the CPU's exit from idle (``vdc_ros_common.lean_executor``); 0 = sleep [s].
        intra_process: with the ``lean`` executor, messages between the process's own
            nodes are direct calls while nothing else subscribes, and a volatile topic
            nobody subscribes to is not published (``vdc_ros_common.intra_process``);
            the other executors ignore it.
    """

    priority: int = 0
    nice: int = 0
    cpus: tuple[int, ...] = ()
    lock_memory: bool = False
    freeze_gc: bool = False
    executor: str = 'lean'
    spin_margin: float = 0.0
    cpu_latency: int = -1
    intra_process: bool = True

    def validate(self) -> RealtimeConfig:
        """Check the values, return self.

        Raises:
            RealtimeError: naming the setting.
        """
        if self.priority != 0 and not PRIORITY_MIN <= self.priority <= PRIORITY_MAX:
            raise RealtimeError(f'realtime.priority = {self.priority}: must be 0 (normal '
                                f'scheduler) or {PRIORITY_MIN}..{PRIORITY_MAX} (SCHED_FIFO)')
        if not NICE_MIN <= self.nice <= NICE_MAX:
            raise RealtimeError(f'realtime.nice = {self.nice}: must be in '
                                f'{NICE_MIN}..{NICE_MAX}')
        if self.nice and self.priority:
            raise RealtimeError(f'realtime.nice = {self.nice} with realtime.priority = '
                                f'{self.priority}: a nice value applies to the normal '
                                'scheduler only; set one of them')
        if any(c < 0 for c in self.cpus) or len(set(self.cpus)) != len(self.cpus):
            raise RealtimeError(f'realtime.cpus = {list(self.cpus)}: must be distinct CPU '
                                'numbers >= 0, or empty for any')
        if self.executor not in EXECUTORS:
            raise RealtimeError(f'realtime.executor = {self.executor!r}: must be one of '
                                + ', '.join(EXECUTORS))
        if not 0.0 <= self.spin_margin <= SPIN_MARGIN_MAX:  # NaN fails too
            raise RealtimeError(f'realtime.spin_margin = {self.spin_margin!r} s: must be in '
                                f'[0, {SPIN_MARGIN_MAX:g}]')
        if self.spin_margin and self.executor != 'lean':
            raise RealtimeError(f'realtime.spin_margin = {self.spin_margin:g} s with '
                                f'realtime.executor = {self.executor!r}: only the lean '
                                'executor spins to its timers')
        if not -1 <= self.cpu_latency <= CPU_LATENCY_MAX:
            raise RealtimeError(f'realtime.cpu_latency = {self.cpu_latency} us: must be -1 '
                                f'(the system setting) or 0..{CPU_LATENCY_MAX}')
        return self

    @property
    def active(self) -> bool:
        """Anything to apply."""
        return bool(self.priority or self.nice or self.cpus or self.lock_memory
                    or self.freeze_gc or self.cpu_latency >= 0)


def threads() -> list[int]:
    """Thread ids of this process."""
    return sorted(int(p.name) for p in Path('/proc/self/task').iterdir())


def apply(config: RealtimeConfig) -> tuple[list[str], list[str]]:
    """Apply ``config`` to this process; return (what was applied, what was refused).

    Each entry is one line for the log. Nothing here raises for a refusal.
    """
    done: list[str] = []
    refused: list[str] = []
    if config.cpus:
        try:
            for tid in threads():
                os.sched_setaffinity(tid, config.cpus)
            done.append(f'CPU affinity {sorted(config.cpus)}')
        except OSError as exc:
            refused.append(f'CPU affinity {sorted(config.cpus)} refused: {exc.strerror}')
    if config.priority:
        try:
            param = os.sched_param(config.priority)
            for tid in threads():
                os.sched_setscheduler(tid, os.SCHED_FIFO, param)
            done.append(f'SCHED_FIFO priority {config.priority}')
        except OSError as exc:
            refused.append(f'SCHED_FIFO priority {config.priority} refused ({exc.strerror}): '
                           'needs CAP_SYS_NICE or an rtprio limit (docs/benchmarks.md)')
    if config.nice:
        try:
            for tid in threads():
                os.setpriority(os.PRIO_PROCESS, tid, config.nice)  # Linux: per thread
            done.append(f'nice {config.nice}')
        except OSError as exc:
            refused.append(f'nice {config.nice} refused ({exc.strerror}): a negative value '
                           'needs CAP_SYS_NICE or an RLIMIT_NICE limit')
    if config.lock_memory:
        message = _lock_memory()
        (refused if 'refused' in message else done).append(message)
    if config.cpu_latency >= 0:
        message = hold_cpu_latency(config.cpu_latency)
        (refused if 'refused' in message else done).append(message)
    if config.freeze_gc:
        gc.collect()
        gc.freeze()
        done.append(f'gc.freeze ({gc.get_freeze_count()} objects)')
    return done, refused


def cpu_latency_limit(device: Path = CPU_LATENCY_DEVICE) -> int:
    """The CPU latency limit in force now, the smallest of all requests [us].

    Raises:
        OSError: when ``device`` cannot be read (it needs root).
    """
    with open(device, 'rb') as f:
        return int(struct.unpack('=i', f.read(4))[0])


def hold_cpu_latency(microseconds: int, device: Path = CPU_LATENCY_DEVICE) -> str:
    """Limit the CPUs' idle-exit latency to ``microseconds`` until this process exits.

    Linux keeps a PM QoS request while its file is open and drops it when the process
    exits, however it exits; the smallest request of all processes applies.

    Returns:
        One line for the log, with ``refused`` in it when the system refused.
    """
    try:
        fd = os.open(device, os.O_WRONLY | os.O_CLOEXEC)
    except OSError as exc:
        return (f'CPU latency limit {microseconds} us refused: {exc.strerror} ({device}; '
                'needs root)')
    try:
        os.write(fd, struct.pack('=i', microseconds))
    except OSError as exc:
        os.close(fd)
        return f'CPU latency limit {microseconds} us refused: {exc.strerror} ({device})'
    _held.append(fd)
    return f'CPU latency limit {microseconds} us ({device} held open)'


def _lock_memory() -> str:
    """mlockall(MCL_CURRENT | MCL_FUTURE), after raising RLIMIT_MEMLOCK if allowed."""
    try:
        _, hard = resource.getrlimit(resource.RLIMIT_MEMLOCK)
        resource.setrlimit(resource.RLIMIT_MEMLOCK, (hard, hard))
    except (ValueError, OSError):
        pass
    libc = ctypes.CDLL(ctypes.util.find_library('c'), use_errno=True)
    if libc.mlockall(_MCL_CURRENT | _MCL_FUTURE) != 0:
        return f'mlockall refused: {os.strerror(ctypes.get_errno())} (RLIMIT_MEMLOCK)'
    return 'memory locked (mlockall)'
