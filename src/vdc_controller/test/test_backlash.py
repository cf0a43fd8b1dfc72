"""Backlash model, inverse (2.57), regressor (2.56) and the adaptive law (2.65)-(2.73)."""

import math

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from vdc_controller.backlash import (
    AdaptiveBacklashInverse,
    BacklashInverseGains,
    MotionBacklashGains,
    MotionBacklashInverse,
    backlash_step,
    normalized_gradient_step,
)
from vdc_controller.errors import ControllerError

M, CR, CL = 0.8, 0.3, -0.2
TRUE = BacklashInverseGains(theta_b0=(M * CR, M, M * CL), adapt=False)
signals = st.lists(st.floats(-10, 10), min_size=2, max_size=200)


@given(signals)
def test_backlash_of_the_true_inverse_is_identity(u_d):
    bsi = AdaptiveBacklashInverse(TRUE, 1e-3)
    u_prev = u_d[0]  # initialisation (2.63): the backlash output starts at u_d(t0)
    for value in u_d:
        v = bsi.inverse(value)
        u = backlash_step(v, u_prev, M, CR, CL)
        assert u == pytest.approx(value, abs=1e-9)
        u_prev = u


@given(signals)
def test_regressor_reproduces_u_d_on_a_branch(u_d):
    bsi = AdaptiveBacklashInverse(TRUE, 1e-3)
    previous = None
    for value in u_d:
        bsi.inverse(value)
        if previous is not None and value != previous:
            th = bsi.theta_b
            w = bsi.omega_b
            assert th[0] * w[0] + th[1] * w[1] + th[2] * w[2] == pytest.approx(-value,
                                                                              abs=1e-9)
            assert w[0] + w[2] == 1.0
        previous = value


def test_backlash_model_holds_inside_the_gap():
    u = backlash_step(1.0, 0.0, 1.0, 0.5, -0.5)
    assert u == 0.5  # right branch: m (v - c_r)
    assert backlash_step(0.2, u, 1.0, 0.5, -0.5) == 0.5  # inside: hold
    assert backlash_step(-0.5, u, 1.0, 0.5, -0.5) == 0.0  # left branch: m (v - c_l)


def test_one_adaptive_step_by_hand():
    gains = BacklashInverseGains(k_ag=0.5, error_filter_time_constant=0.1)
    dt = 1e-3
    bsi = AdaptiveBacklashInverse(gains, dt)
    a = math.exp(-dt / 0.1)
    b = 0.5 * (1 - a)
    bsi.inverse(0.0)
    bsi.adapt(0.0)  # xi, zeta were zero: no update; filters take omega_b(0)
    th0 = list(bsi.theta_b)
    w0 = bsi.omega_b
    xi = [b * w for w in w0]
    zeta = b * sum(t * w for t, w in zip(th0, w0, strict=True))
    bsi.inverse(1.0)
    error = 0.3
    bsi.adapt(error)
    delta = sum(t * x for t, x in zip(th0, xi, strict=True)) - zeta
    kappa = error + delta
    norm = 1 + sum(x * x for x in xi) + delta**2
    expected = [min(max(t - g * x * kappa / norm, lo), hi) for t, g, x, lo, hi in
                zip(th0, gains.gamma, xi, gains.lower, gains.upper, strict=True)]
    assert bsi.theta_b == pytest.approx(expected, rel=1e-12)


@settings(max_examples=60)
@given(steps=st.lists(st.tuples(st.floats(-10, 10), st.floats(-1e4, 1e4)), min_size=1,
                     max_size=300))
def test_projection_keeps_theta_b_in_its_box(steps):
    gains = BacklashInverseGains(gamma=(1.9, 1.9, 1.9), k_ag=50.0)
    bsi = AdaptiveBacklashInverse(gains, 1e-3)
    for value, error in steps:
        bsi.inverse(value)
        bsi.adapt(error)
        for th, lo, hi in zip(bsi.theta_b, gains.lower, gains.upper, strict=True):
            assert lo <= th <= hi
        assert math.isfinite(bsi.v)


def test_box_is_2_68_to_2_70():
    g = BacklashInverseGains(m_min=0.2, m_max=1.5, c_r_max=0.4, c_l_max=0.3)
    assert g.lower == (0.0, 0.2, -1.5 * 0.3)
    assert g.upper == (1.5 * 0.4, 1.5, 0.0)


@pytest.mark.parametrize('changes, words', [
    ({'gamma': (0.02, 2.0, 0.02)}, 'gamma'),
    ({'gamma': (0.0, 0.02, 0.02)}, 'gamma'),
    ({'theta_b0': (0.05, 0.25, 0.05)}, 'theta_b0.2.*outside'),
    ({'theta_b0': (0.05, 5.0, -0.05)}, 'theta_b0.1.*outside'),
    ({'k_ag': -1.0}, 'k_ag'),
    ({'m_min': 3.0}, 'm_min'),
])
def test_invalid_settings_are_named(changes, words):
    with pytest.raises(ControllerError, match=words):
        BacklashInverseGains(**changes).validate()


def test_normalized_gradient_step_moves_against_the_error():
    theta = normalized_gradient_step([0.0, 1.0], [1.0, 0.0], 0.0, 0.5, (0.1, 0.1),
                                     (-1.0, 0.0), (1.0, 2.0))
    assert theta[0] == pytest.approx(-0.1 * 0.5 / 2.0)
    assert theta[1] == 1.0


def test_motion_inverse_moves_to_the_loaded_flank_at_the_rate_limit():
    gains = MotionBacklashGains(adapt=False, max_rate=0.5, torque_hysteresis=5.0)
    inv = MotionBacklashInverse(gains, 1e-3)
    assert inv.offset_rate(2.0) == 0.0  # inside the hysteresis band: no flank yet
    rate = inv.offset_rate(100.0)
    assert rate == pytest.approx(0.5)
    for _ in range(100):
        inv.offset_rate(100.0)
    assert inv.offset == pytest.approx(math.radians(gains.c_r0))
    for _ in range(100):
        inv.offset_rate(-100.0)
    assert inv.offset == pytest.approx(math.radians(gains.c_l0))
    assert inv.theta_b == (gains.c_r0, 1.0, gains.c_l0)


@settings(max_examples=40)
@given(steps=st.lists(st.tuples(st.floats(-1e3, 1e3), st.floats(-1e3, 1e3)), min_size=1,
                     max_size=300))
def test_motion_gaps_stay_in_their_box(steps):
    gains = MotionBacklashGains(gamma=(1.9, 1.9), k_ag=20.0)
    inv = MotionBacklashInverse(gains, 1e-3)
    for tau, error in steps:
        inv.offset_rate(tau)
        inv.adapt(error)
        assert 0.0 <= inv.c[0] <= gains.c_max
        assert -gains.c_max <= inv.c[1] <= 0.0
