"""Ziegler-Nichols on the plant model (thesis 4.2)."""

import math

import pytest

from vdc_experiments import config, zn


def test_ultimate_gain_experiment_brackets_a_sustained_oscillation():
    plant = config.plant_params()
    result = zn.tune(plant, iterations=8)
    # The loop oscillates near the hydraulic-mechanical resonance (2-4 Hz) ...
    assert 0.2 < result.t_c < 0.6
    # ... and Table 4.1's k_P = 0.1 V/deg is of the order of k_c / 2 found here.
    kp_deg = result.gains.kp * math.pi / 180.0
    assert 0.03 < kp_deg < 0.3
    ratios = dict(result.trials)
    below = [r for k, r in ratios.items() if k < result.k_c / 1.2]
    above = [r for k, r in ratios.items() if k > result.k_c * 1.2]
    assert below and max(below) < 1.0
    assert above and min(above) >= 1.0
    assert result.gains.ki == pytest.approx(2 * result.gains.kp / result.t_c)
