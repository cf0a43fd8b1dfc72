"""The real-time settings, applied to a child process (the test process stays as it is)."""

import multiprocessing
import os

import pytest

from vdc_common.realtime import (
    CPU_LATENCY_DEVICE,
    RealtimeConfig,
    RealtimeError,
    apply,
    cpu_latency_limit,
    hold_cpu_latency,
)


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
    latency = None  # the system's limit while the child runs
    if config.cpu_latency >= 0 and os.access(CPU_LATENCY_DEVICE, os.R_OK):
        latency = cpu_latency_limit()
    return {'done': done, 'refused': refused, 'policies': policies, 'nices': nices,
            'locked_kb': locked_kb, 'latency': latency,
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
    (RealtimeConfig(spin_margin=-1e-4), 'realtime.spin_margin = -0.0001 s: must be in [0, 0.001]'),
    (RealtimeConfig(spin_margin=2e-3), 'realtime.spin_margin = 0.002 s: must be in [0, 0.001]'),
    (RealtimeConfig(spin_margin=float('nan')), 'realtime.spin_margin = nan s'),
    (RealtimeConfig(cpu_latency=-2), 'realtime.cpu_latency = -2 us: must be -1'),
    (RealtimeConfig(cpu_latency=2_000_000), 'realtime.cpu_latency = 2000000 us'),
    (RealtimeConfig(spin_margin=3e-4, executor='single'),
     "realtime.spin_margin = 0.0003 s with realtime.executor = 'single'"),
])
def test_invalid_settings_are_named(config, words):
    with pytest.raises(RealtimeError, match=words.replace('[', r'\[').replace(']', r'\]')):
        config.validate()


def test_a_spin_margin_up_to_one_period_with_the_lean_executor_is_valid():
    for margin in (0.0, 3e-4, 1e-3):
        assert RealtimeConfig(spin_margin=margin).validate().spin_margin == margin
    assert not RealtimeConfig(spin_margin=3e-4).active  # the executor's, nothing to apply


@pytest.mark.skipif(not os.access(CPU_LATENCY_DEVICE, os.W_OK), reason='needs root')
def test_a_cpu_latency_limit_holds_while_the_process_runs_and_ends_with_it():
    before = cpu_latency_limit()
    result = run_in_child(RealtimeConfig(cpu_latency=7).validate())
    assert result['done'] == [f'CPU latency limit 7 us ({CPU_LATENCY_DEVICE} held open)']
    assert result['latency'] == min(7, before)  # the smallest request applies
    assert cpu_latency_limit() == before  # the child exited: its request went with it


def test_a_refused_cpu_latency_limit_is_one_line(tmp_path):
    line = hold_cpu_latency(0, device=tmp_path / 'missing' / 'cpu_dma_latency')
    assert 'CPU latency limit 0 us refused: No such file or directory' in line
