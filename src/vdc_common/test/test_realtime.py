"""The real-time settings, applied to a child process (the test process stays as it is)."""

import multiprocessing
import os

import pytest

from vdc_common.realtime import RealtimeConfig, RealtimeError, apply


def run_in_child(config: RealtimeConfig) -> dict:
    ctx = multiprocessing.get_context('spawn')
    with ctx.Pool(1) as pool:
        return pool.apply(_child, (config,))


def _child(config: RealtimeConfig) -> dict:
    import threading
    import time

    worker = threading.Thread(target=time.sleep, args=(2.0,), daemon=True)
    worker.start()  # a second thread: it gets the settings too
    done, refused = apply(config)
    tids = [int(p) for p in os.listdir('/proc/self/task')]
    policies = {tid: os.sched_getscheduler(tid) for tid in tids}
    nices = {tid: os.getpriority(os.PRIO_PROCESS, tid) for tid in tids}
    status = open('/proc/self/status').read()
    locked_kb = int(next(line.split()[1] for line in status.splitlines()
                         if line.startswith('VmLck')))
    return {'done': done, 'refused': refused, 'policies': policies, 'nices': nices,
            'locked_kb': locked_kb,
            'cpus': sorted(os.sched_getaffinity(0)), 'threads': len(policies)}


def test_defaults_change_nothing():
    assert not RealtimeConfig().active
    assert apply(RealtimeConfig()) == ([], [])


@pytest.mark.skipif(os.geteuid() != 0, reason='SCHED_FIFO and mlockall need root here')
def test_every_thread_gets_fifo_affinity_and_locked_memory():
    result = run_in_child(RealtimeConfig(priority=10, cpus=(0,), lock_memory=True,
                                         freeze_gc=True).validate())
    assert result['refused'] == [], result
    assert result['threads'] >= 2
    assert set(result['policies'].values()) == {os.SCHED_FIFO}, result
    assert result['cpus'] == [0]
    assert result['locked_kb'] > 0
    assert any(line.startswith('gc.freeze') for line in result['done'])


def test_a_nice_value_reaches_every_thread_on_the_normal_scheduler():
    # Raising the nice value needs no privilege; lowering it below 0 needs CAP_SYS_NICE.
    nice = 5 if os.geteuid() != 0 else -7
    result = run_in_child(RealtimeConfig(nice=nice).validate())
    assert result['refused'] == [], result
    assert result['done'] == [f'nice {nice}']
    assert result['threads'] >= 2
    assert set(result['nices'].values()) == {nice}, result
    assert set(result['policies'].values()) == {os.SCHED_OTHER}


def test_a_refused_setting_is_reported_and_the_process_runs_on():
    # CPU 4095 does not exist: the kernel refuses the affinity; the rest still applies.
    result = run_in_child(RealtimeConfig(cpus=(4095,), freeze_gc=True))
    assert len(result['refused']) == 1 and 'CPU affinity [4095] refused' in result['refused'][0]
    assert any(line.startswith('gc.freeze') for line in result['done'])


@pytest.mark.parametrize('config, words', [
    (RealtimeConfig(priority=100), 'realtime.priority = 100'),
    (RealtimeConfig(priority=-1), 'realtime.priority = -1'),
    (RealtimeConfig(nice=20), 'realtime.nice = 20: must be in -20..19'),
    (RealtimeConfig(nice=-5, priority=10), 'realtime.nice = -5 with realtime.priority = 10'),
    (RealtimeConfig(cpus=(1, 1)), 'realtime.cpus = [1, 1]'),
    (RealtimeConfig(cpus=(-1,)), 'realtime.cpus = [-1]'),
    (RealtimeConfig(executor='multi'), "realtime.executor = 'multi': must be one of single, "
                                       'events'),
])
def test_invalid_settings_are_named(config, words):
    with pytest.raises(RealtimeError, match=words.replace('[', r'\[').replace(']', r'\]')):
        config.validate()
