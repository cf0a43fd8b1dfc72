"""Closed loops on the plant model: the thesis ranking, determinism, adaptation bounds."""

import numpy as np
import pytest

from vdc_controller.presets import make_controller, vdc_config
from vdc_experiments import closed_loop, config

DURATION = 40.0


@pytest.fixture(scope='module')
def runs():
    flat = config.controller_parameters()
    plant = config.plant_params()
    profile = config.reference_profile()
    logs = {}
    for law in ('pid', 'vdc', 'vdc_bsi', 'vdc_adaptive'):
        controller = make_controller(law, flat, 1e-3)
        logs[law] = closed_loop.run(controller, plant, profile, DURATION)
    return logs


def steady_max(log, window=10.0):
    steady = log['t'] >= log['t'][-1] - window
    return float(np.max(np.abs(np.degrees(log['error'][steady]))))


def test_ranking_pid_vdc_vdc_bsi(runs):
    pid, vdc, bsi = (steady_max(runs[k]) for k in ('pid', 'vdc', 'vdc_bsi'))
    assert pid > vdc > bsi
    # The tracking errors are what a working loop gives: bounded and small for VDC.
    assert vdc < 0.5 and pid < 6.0


def test_parameter_adaptation_improves_on_vdc(runs):
    assert steady_max(runs['vdc_adaptive']) < steady_max(runs['vdc'])


def test_lock_step_runs_are_deterministic():
    flat = config.controller_parameters()
    plant = config.plant_params()
    profile = config.reference_profile()
    a = closed_loop.run(make_controller('vdc_adaptive', flat, 1e-3), plant, profile, 2.0)
    b = closed_loop.run(make_controller('vdc_adaptive', flat, 1e-3), plant, profile, 2.0)
    for key in closed_loop.LOG_FIELDS:
        np.testing.assert_array_equal(a[key], b[key])


def test_adaptive_estimates_stay_within_bounds_in_closed_loop(runs):
    cfg = vdc_config('vdc_adaptive', config.controller_parameters())
    lower, upper = cfg.adaptation.lower_ratio, cfg.adaptation.upper_ratio
    log = runs['vdc_adaptive']
    assert np.all(np.isfinite(log['u']))
    tb1, tb3 = log['theta_b1'], log['theta_b3']
    assert np.all((tb1 >= 0.0) & (tb1 <= cfg.motion_bsi.c_max))
    assert np.all((tb3 <= 0.0) & (tb3 >= -cfg.motion_bsi.c_max))
    assert lower < 1.0 < upper
