"""mu (4.8) and the other comparison metrics on signals with known answers."""

import math

import numpy as np
import pytest

from vdc_experiments.metrics import THESIS_VELOCITY_DEG_S, measured_velocity, tracking_metrics


def test_known_error_gives_known_mu():
    t = np.arange(0.0, 60.0, 1e-3)
    theta_d = np.radians(10.0) * np.sin(t) + np.radians(12.0)
    error = np.radians(0.5) * np.sin(3.0 * t)  # 0.5 deg peak
    theta = theta_d - error
    saturated = (t < 6.0).astype(float)
    m = tracking_metrics(t, theta_d, theta, saturated)
    assert m['steady_max_abs_error_deg'] == pytest.approx(0.5, rel=1e-4)
    assert m['rms_error_deg'] == pytest.approx(0.5 / math.sqrt(2.0), rel=1e-3)
    # Measured motion: 10 deg/s from the sine plus 1.5 deg/s from the error term.
    assert m['max_velocity_deg_s'] == pytest.approx(10.0 - 1.5, rel=2e-2)
    assert m['mu_s'] == pytest.approx(0.5 / m['max_velocity_deg_s'])
    assert m['mu_thesis_s'] == pytest.approx(0.5 / THESIS_VELOCITY_DEG_S)
    assert m['valve_saturation_fraction'] == pytest.approx(0.1, abs=1e-4)


def test_thesis_arithmetic_reproduces_its_mu():
    # 5.3319 deg / 57.2958 deg/s = 0.0931 s (thesis 4.4.2).
    assert 5.3319 / THESIS_VELOCITY_DEG_S == pytest.approx(0.0931, abs=5e-5)


def test_velocity_ignores_quantisation_steps():
    t = np.arange(0.0, 10.0, 1e-3)
    q = 2 * math.pi / 4096
    theta = np.floor((0.2 + 0.1745 * np.sin(t)) / q) * q
    v = measured_velocity(t, theta)
    assert np.max(np.abs(v)) == pytest.approx(0.1745, rel=0.05)
