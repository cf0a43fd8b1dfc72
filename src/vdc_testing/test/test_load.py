import os
import time
from pathlib import Path

from vdc_testing.load import BackgroundLoad


def cpu_seconds_of_children() -> float:
    times = os.times()
    return times.children_user + times.children_system


def cores_available() -> float:
    """The cores this process may use: its affinity, capped by a cgroup v1 CPU quota.

    (``tools/slowhost`` emulates a slower host by such a quota: the processes then get a
    share of the cores, not slower ones.)
    """
    cores = float(len(os.sched_getaffinity(0)))
    for line in Path('/proc/self/cgroup').read_text().splitlines():
        _, controllers, path = line.split(':', 2)
        if 'cpu' not in controllers.split(','):
            continue
        group = Path('/sys/fs/cgroup/cpu') / path.lstrip('/')
        try:
            quota = int((group / 'cpu.cfs_quota_us').read_text())
            period = int((group / 'cpu.cfs_period_us').read_text())
        except (OSError, ValueError):
            continue
        if quota > 0:
            cores = min(cores, quota / period)
    return cores


def test_the_load_keeps_the_cores_busy_and_ends_by_itself():
    before = cpu_seconds_of_children()
    load = BackgroundLoad(duration=1.5, busy_processes=2, memory=False).start()
    started = time.monotonic()
    for proc in load.processes:
        proc.join(timeout=20.0)  # ends by itself at its deadline
    elapsed = time.monotonic() - started
    assert all(not p.is_alive() for p in load.processes)
    assert all(p.exitcode == 0 for p in load.processes)
    assert elapsed < 15.0
    # Two busy loops for 1.5 s: about 3 s of CPU on two free cores (less if the machine was
    # shared); at least a third of what the cores this process may use give in 1.5 s.
    assert cpu_seconds_of_children() - before > 1.5 * min(2.0, cores_available()) / 3.0
    load.stop()


def test_stop_ends_it_early():
    load = BackgroundLoad(duration=300.0, busy_processes=1, memory=True).start()
    time.sleep(0.5)
    assert all(p.is_alive() for p in load.processes)
    started = time.monotonic()
    load.stop()
    assert time.monotonic() - started < 5.0
    assert load.processes == []
    assert '1 busy loops + a 64 MiB memory stream' in load.describe()
