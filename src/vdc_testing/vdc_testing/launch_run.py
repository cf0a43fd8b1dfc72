"""The real-time launch as a user runs it, stopped by a signal: how long until it is gone.

``RealtimeLaunch`` starts ``ros2 launch vdc_bringup thesis_experiment.launch.py law:=...
mode:=realtime realtime:=true`` in a session of its own (so that every process it starts
can be found afterwards by its session id, whatever its parent), waits for the plant's
real-time loop, and ``stop`` sends one signal to the ``ros2 launch`` process alone (as
systemd, a container runtime or ``kill`` send it) or to its process group (a terminal's
Ctrl-C) and measures when the last process of the session is gone.
``bench/bench_stop.py`` and ``test_realtime_stop.py`` use it.
"""

from __future__ import annotations

import contextlib
import os
import re
import select
import signal
import subprocess
import time
from collections.abc import Iterator
from dataclasses import dataclass, field
from pathlib import Path

from vdc_testing.rostools import ros2_env

#: The plant's log line once its real-time loop runs.
LOOP_STARTED = 'graph ready, starting the real-time loop'
#: SCHED_FIFO priority of the thread that times a stop: above the loop's 50.
TIMER_PRIORITY = 70
#: ``ros2 launch``'s lines when a process did not stop on SIGINT in time.
ESCALATIONS = ("sending signal 'SIGTERM'", "sending signal 'SIGKILL'")


def session_pids(sid: int) -> list[int]:
    """The processes of session ``sid`` still alive (zombies count as gone)."""
    pids = []
    for entry in os.scandir('/proc'):
        if not entry.name.isdigit():
            continue
        try:
            stat = Path(entry.path, 'stat').read_text()
        except OSError:
            continue
        fields = stat[stat.rindex(')') + 2:].split()
        if fields[0] != 'Z' and int(fields[3]) == sid:  # state, ppid, pgrp, session
            pids.append(int(entry.name))
    return pids


def describe(pids: list[int]) -> str:
    """``pid name`` of each process, for a failure message."""
    out = []
    for pid in pids:
        try:
            name = Path(f'/proc/{pid}/comm').read_text().strip()
        except OSError:
            name = '?'
        out.append(f'{pid} {name}')
    return ', '.join(out)


@contextlib.contextmanager
def _waiting_ahead() -> Iterator[None]:
    """This thread at SCHED_FIFO while it times a stop, if allowed.

    It only sleeps in ``poll`` on the processes' pidfds, so it costs no CPU; at a normal
    priority on a loaded machine its wakeups came late, and every process looked gone at
    once when it ran again.
    """
    try:
        before = os.sched_getscheduler(0), os.sched_getparam(0)
        os.sched_setscheduler(0, os.SCHED_FIFO, os.sched_param(TIMER_PRIORITY))
    except OSError:
        yield
        return
    try:
        yield
    finally:
        os.sched_setscheduler(0, before[0], before[1])


@dataclass
class StopResult:
    """One stop: what it took and what it left.

    Attributes:
        signal: the signal sent to ``ros2 launch``.
        seconds: from the signal until no process of the launch's session was left [s],
            or None if some were still alive at the deadline.
        survivors: ``pid name`` of the processes alive at the deadline.
        launch_code: the exit code of ``ros2 launch`` (None: still running).
        escalated: ``ros2 launch`` had to send SIGTERM or SIGKILL to a node.
        bag: the recorded MCAP file (None: none written).
        gone: ``pid name`` -> seconds from the signal until that process was gone.
    """

    signal: str
    seconds: float | None
    survivors: str
    launch_code: int | None
    escalated: bool
    bag: Path | None
    gone: dict[str, float] = field(default_factory=dict)


@dataclass
class RealtimeLaunch:
    """``ros2 launch`` of the real-time graph, in a session of its own.

    Attributes:
        root: the project checkout (``install/`` with the built packages).
        out: a directory for the bag and the launch's log.
        law: the controller's law.
        duration: the plant's ``duration:=`` [s].
        extra: more ``name:=value`` launch arguments.
    """

    root: Path
    out: Path
    law: str = 'vdc_adaptive'
    duration: float = 5.0
    extra: tuple[str, ...] = ('robot_state_publisher:=false',)
    env: dict[str, str] = field(default_factory=dict)
    proc: subprocess.Popen[bytes] | None = None

    @property
    def log(self) -> Path:
        """The launch's stdout and stderr."""
        return self.out / 'launch.log'

    @property
    def bag_dir(self) -> Path:
        """The bag directory given as ``bag:=``."""
        return self.out / 'bag'

    def command(self) -> list[str]:
        """The command line a user types."""
        return ['ros2', 'launch', 'vdc_bringup', 'thesis_experiment.launch.py',
                f'law:={self.law}', 'mode:=realtime', f'duration:={self.duration}',
                'realtime:=true', f'bag:={self.bag_dir}', *self.extra]

    def start(self) -> None:
        """Start it (stdin closed, output to ``log``)."""
        self.out.mkdir(parents=True, exist_ok=True)
        env = ros2_env(self.env)
        with open(self.log, 'wb') as log:
            self.proc = subprocess.Popen(self.command(), env=env, stdin=subprocess.DEVNULL,
                                         stdout=log, stderr=subprocess.STDOUT,
                                         start_new_session=True, cwd=self.out)

    def text(self) -> str:
        """The launch's log so far."""
        return self.log.read_text(errors='replace') if self.log.exists() else ''

    def wait_for(self, pattern: str, timeout: float) -> bool:
        """Wait until ``pattern`` (a regular expression) is in the log, or the launch ended."""
        assert self.proc is not None
        deadline = time.monotonic() + timeout
        regex = re.compile(pattern)
        while time.monotonic() < deadline:
            if regex.search(self.text()):
                return True
            if self.proc.poll() is not None:
                return bool(regex.search(self.text()))
            time.sleep(0.05)
        return False

    def stop(self, signum: int, deadline: float, group: bool = False) -> StopResult:
        """Send ``signum`` to ``ros2 launch``; wait up to ``deadline`` s for its session.

        ``group``: to its whole process group, as a terminal sends Ctrl-C (every node gets
        it at once, and ``ros2 launch`` passes one more on); else to ``ros2 launch`` alone,
        as systemd, a container runtime or ``kill`` send it. On a miss, every survivor is
        killed (SIGKILL to the session) before returning.
        """
        assert self.proc is not None
        sid = self.proc.pid
        names = {pid: describe([pid]) for pid in session_pids(sid)}
        watched: dict[int, int] = {}  # pidfd -> pid: readable once the process has exited
        for pid in names:
            try:
                watched[os.pidfd_open(pid)] = pid
            except ProcessLookupError:
                pass
        poller = select.poll()
        for fd in watched:
            poller.register(fd, select.POLLIN)
        gone: dict[str, float] = {}
        seconds: float | None = None
        with _waiting_ahead():
            t0 = time.monotonic()
            if group:
                os.killpg(sid, signum)  # the launch leads its session's only process group
            else:
                os.kill(sid, signum)
            while watched:
                left_ms = int((deadline - (time.monotonic() - t0)) * 1000)
                if left_ms <= 0:
                    break
                for fd, _ in poller.poll(left_ms):
                    gone[names[watched.pop(fd)]] = time.monotonic() - t0
                    poller.unregister(fd)
                    os.close(fd)
        for fd in watched:
            os.close(fd)
        self.proc.poll()  # reap ros2 launch itself
        survivors = session_pids(sid)
        if not survivors and len(gone) == len(names):
            seconds = max(gone.values(), default=0.0)
        left = describe(survivors)
        for pid in survivors:
            try:
                os.kill(pid, signal.SIGKILL)
            except ProcessLookupError:
                pass
        try:
            code: int | None = self.proc.wait(timeout=10.0)
        except subprocess.TimeoutExpired:
            code = None
        bags = sorted(self.bag_dir.glob('*.mcap'))
        text = self.text()
        name = signal.Signals(signum).name + (' to the group' if group else '')
        return StopResult(name, seconds, left, code,
                          any(e in text for e in ESCALATIONS), bags[0] if bags else None,
                          gone)

    def kill(self) -> None:
        """SIGKILL every process of the session (a test's clean-up)."""
        if self.proc is None:
            return
        for pid in session_pids(self.proc.pid):
            try:
                os.kill(pid, signal.SIGKILL)
            except ProcessLookupError:
                pass
        self.proc.poll()
