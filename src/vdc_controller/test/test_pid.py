"""PID (4.3)-(4.8): the law, clamp, anti-windup, Ziegler-Nichols."""

import math

import numpy as np
import pytest

from vdc_controller.errors import ControllerError
from vdc_controller.pid import PidController, PidGains, find_critical_gain, oscillation_metrics
from vdc_controller.types import Reference, SensorSample


def sample(theta: float) -> SensorSample:
    return SensorSample(theta, 5e6, 4e6, 1e7)


def test_output_is_the_sum_of_4_3():
    gains = PidGains(kp=2.0, ki=3.0, kd=0.5)
    dt = 1e-3
    pid = PidController(gains, dt)
    integral = 0.0
    for k in range(10):
        theta = 0.001 * k * k * dt  # accelerating shaft
        ref = Reference(0.1, 0.2, 0.0)
        out = pid.update(ref, sample(theta))
        error = 0.1 - theta
        integral += error * dt
        assert out.p_term == pytest.approx(2.0 * error)
        assert out.i_term == pytest.approx(3.0 * integral)
        assert out.d_term == pytest.approx(0.5 * (0.2 - out.omega))
        assert out.u == pytest.approx(out.p_term + out.i_term + out.d_term)


def test_clamp_and_conditional_integration():
    pid = PidController(PidGains(kp=100.0, ki=10.0, kd=0.0, u_max=10.0), 1e-3)
    for _ in range(1000):
        out = pid.update(Reference(1.0, 0.0, 0.0), sample(0.0))
    assert out.u == 10.0 and out.saturated
    assert out.i_term == 0.0  # frozen while saturated in the error's direction
    # Once the error reverses, the output leaves saturation at once: no wind-up.
    out = pid.update(Reference(-0.01, 0.0, 0.0), sample(0.0))
    assert out.u == pytest.approx(100.0 * -0.01 + 10.0 * (-0.01 * 1e-3))


def test_ziegler_nichols_rules_4_6_to_4_8():
    g = PidGains.ziegler_nichols(k_c=8.0, t_c=0.4)
    assert (g.kp, g.ki, g.kd) == pytest.approx((4.0, 20.0, 0.2))
    with pytest.raises(ControllerError):
        PidGains.ziegler_nichols(0.0, 1.0)


def test_negative_gain_is_rejected_by_name():
    with pytest.raises(ControllerError, match='pid.kd'):
        PidGains(1.0, 0.0, -1.0).validate()


def test_oscillation_metrics_on_known_signals():
    t = np.arange(0.0, 10.0, 1e-3)
    growing = np.exp(0.1 * t) * np.sin(2 * math.pi * t / 0.5)
    ratio, period = oscillation_metrics(t, growing)
    assert period == pytest.approx(0.5, rel=1e-2)
    assert ratio == pytest.approx(math.exp(0.1 * 0.5), rel=1e-2)
    assert oscillation_metrics(t, np.zeros_like(t))[0] == 0.0


@pytest.mark.parametrize('rate', [-0.3, 0.1])
def test_noise_on_the_oscillation_makes_no_peaks_of_its_own(rate):
    # A quarter-count of encoder noise on a 0.5 deg oscillation (the Z-N experiment's).
    t = np.arange(0.0, 6.0, 1e-3)
    noise = np.random.default_rng(0).normal(0.0, 3.8e-4, t.size)
    signal = math.radians(0.5) * np.exp(rate * t) * np.sin(2 * math.pi * t / 0.4) + noise
    ratio, period = oscillation_metrics(t, signal)
    assert period == pytest.approx(0.4, rel=2e-2)
    assert ratio == pytest.approx(math.exp(rate * 0.4), rel=5e-2)


def test_critical_gain_search_finds_the_boundary():
    # Synthetic loop: decay rate (k - 3) / 10 per second, period 0.5 s.
    t = np.arange(0.0, 12.0, 1e-3)

    def experiment(k: float):
        return t, np.exp((k - 3.0) / 10.0 * t) * np.sin(4 * math.pi * t)

    result = find_critical_gain(experiment, 1.0, 30.0, iterations=20)
    assert result.k_c == pytest.approx(3.0, rel=1e-3)
    assert result.t_c == pytest.approx(0.5, rel=1e-2)
    assert result.gains.kp == pytest.approx(1.5, rel=1e-3)
    with pytest.raises(ControllerError, match='k_low'):
        find_critical_gain(experiment, 10.0, 30.0)


@pytest.mark.parametrize('kd, omega_d, level', [(0.0, 0.0, 10.0), (1.0, 5.0, 5.0)])
def test_the_integral_freezes_where_the_whole_trial_output_reaches_the_limit(kd, omega_d,
                                                                              level):
    # p = 0.01 V, d = kd omega_d: the integral stops growing once p + i + d would exceed
    # 10 V, so i ends just below level - p.
    pid = PidController(PidGains(kp=1.0, ki=1000.0, kd=kd, u_max=10.0), 1e-3)
    out = None
    for _ in range(3000):
        out = pid.update(Reference(0.01, omega_d, 0.0), sample(0.0))
    assert level - 0.01 - 1000.0 * 0.01 * 1e-3 <= out.i_term <= level - 0.01


def test_the_held_output_reports_the_integral_it_keeps():
    pid = PidController(PidGains(kp=1.0, ki=3.0, kd=0.0), 1e-3)
    for _ in range(100):
        pid.update(Reference(0.1, 0.0, 0.0), sample(0.0))
    assert pid.held().i_term == pytest.approx(3.0 * 100 * 0.1 * 1e-3)
    assert pid.held().u == 0.0


def test_an_unfinished_rise_at_the_end_is_no_peak():
    # A sustained oscillation cut 0.02 s before a crest: three peaks, ratio 1.
    t = np.arange(0.0, 1.28, 1e-3)
    ratio, period = oscillation_metrics(t, np.sin(2 * math.pi * t / 0.4))
    assert ratio == pytest.approx(1.0, abs=1e-3)
    assert period == pytest.approx(0.4, rel=1e-2)
