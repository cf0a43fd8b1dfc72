import json
import os
import subprocess
import sys

import numpy as np
import pytest

from vdc_testing.sleeper import SleeperError, measure, stats

MS = 1_000_000  # [ns]


def test_stats_of_one_late_wakeup():
    """101 deadlines 1 ms apart, all met on time but one, which wakes 4 ms late."""
    deadlines = np.arange(101, dtype=np.int64) * MS
    wakeups = deadlines.copy()
    wakeups[50] += 4 * MS
    s = stats(deadlines, wakeups)
    assert s.samples == 101
    assert s.period_p50 == pytest.approx(1e-3)
    assert s.period_max == pytest.approx(5e-3)  # 49 -> 50: one period plus the 4 ms
    assert s.late_max == pytest.approx(4e-3)
    assert s.over_3ms == 1  # the interval after it is 1 ms - 4 ms < 0, not over
    assert s.period_p99 < s.period_max


def test_stats_refuses_too_few_or_mismatched_wakeups():
    with pytest.raises(SleeperError):
        stats(np.array([0]), np.array([0]))
    with pytest.raises(SleeperError):
        stats(np.array([0, MS]), np.array([0, MS, 2 * MS]))


def test_a_short_run_wakes_once_per_deadline_never_early():
    s = measure(0.05, period=1e-3)
    assert s.samples == 50
    assert s.period_p50 > 0.0
    assert s.late_max >= 0.0  # a monotonic sleep never returns before its deadline
    assert s.late_p99 <= s.late_max


def test_spinning_to_the_deadline_never_wakes_early_either():
    s = measure(0.05, period=1e-3, spin=5e-4)
    assert s.samples == 50
    assert s.late_max >= 0.0  # the busy wait ends at the deadline, not before


@pytest.mark.parametrize('kwargs', [{'seconds': 0.0}, {'seconds': 1.0, 'period': 0.0},
                                    {'seconds': 1.0, 'priority': 100},
                                    {'seconds': 1.0, 'spin': -1e-4},
                                    {'seconds': 1.0, 'spin': 2e-3}])
def test_bad_settings_are_refused(kwargs):
    with pytest.raises(SleeperError):
        measure(**kwargs)


def test_the_command_line_prints_one_json_line():
    env = {**os.environ, 'PYTHONPATH': os.pathsep.join(sys.path)}
    out = subprocess.run([sys.executable, '-m', 'vdc_testing.sleeper', '--seconds', '0.02'],
                         capture_output=True, text=True, timeout=60, env=env, check=True).stdout
    assert json.loads(out)['samples'] == 20
    bad = subprocess.run([sys.executable, '-m', 'vdc_testing.sleeper', '--seconds', '-1'],
                         capture_output=True, text=True, timeout=60, env=env)
    assert bad.returncode == 2 and 'must be > 0' in bad.stderr
    if os.access('/dev/cpu_dma_latency', os.W_OK):
        out = subprocess.run([sys.executable, '-m', 'vdc_testing.sleeper', '--seconds', '0.02',
                              '--spin', '0.0003', '--cpu-latency', '0'], capture_output=True,
                             text=True, timeout=60, env=env, check=True).stdout
        assert json.loads(out)['samples'] == 20
