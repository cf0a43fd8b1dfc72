"""The state-variable filter and the least-squares arm identifier against their equations."""

import math

import pytest

from vdc_controller.identification import ArmIdentifier, SecondOrderFilter

NOMINAL = (153.23, 1532.6, 20.0, 100.0)
HANGING = math.radians(12.0)
EPS = 2e-3
PRIOR = (0.1, 0.5, 0.5, 0.5)  # controller.yaml's
WIDE = (0.5, 0.5, 0.5, 0.5)


def test_the_filter_has_unit_gain_and_its_acceleration_is_its_second_difference():
    f = SecondOrderFilter(2.0 * math.pi, 1e-3)
    xs, velocities, accelerations = [], [], []
    for k in range(20000):
        f.update(1.0 + 0.2 * math.sin(0.5 * k * 1e-3))
        xs.append(f.x)
        velocities.append(f.velocity)
        accelerations.append(f.acceleration)
    # s H[u] and s^2 H[u] at tick k are the central differences of H[u] about k.
    for k in range(100, 19000, 997):
        first = (xs[k + 1] - xs[k - 1]) / 2e-3
        second = (xs[k + 1] - 2.0 * xs[k] + xs[k - 1]) / 1e-6
        assert velocities[k] == pytest.approx(first, rel=1e-6, abs=1e-12)
        assert accelerations[k] == pytest.approx(second, rel=1e-6, abs=1e-9)
    # Unit DC gain: a constant input is followed exactly.
    g = SecondOrderFilter(2.0 * math.pi, 1e-3)
    for _ in range(20000):
        g.update(3.0)
    assert g.x == pytest.approx(3.0, rel=1e-9) and g.velocity == pytest.approx(0.0, abs=1e-9)


def arm_torque(theta, omega, alpha, params):
    j, mgl, tc, b = params
    return j * alpha + mgl * math.sin(theta - HANGING) + tc * math.tanh(omega / EPS) + b * omega


def identify(truth, duration=60.0, excite=True, prior=PRIOR):
    ident = ArmIdentifier(NOMINAL, HANGING, EPS, 2.0 * math.pi, 1e-3, 10, prior, 60.0)
    for k in range(int(duration / 1e-3)):
        t = k * 1e-3
        a1, a2 = math.radians(10.0), math.radians(1.0) if excite else 0.0
        w2 = 2.0 * math.pi
        theta = HANGING + a1 * math.sin(t) + a2 * math.sin(w2 * t)
        omega = a1 * math.cos(t) + a2 * w2 * math.cos(w2 * t)
        alpha = -a1 * math.sin(t) - a2 * w2 * w2 * math.sin(w2 * t)
        ident.update(theta, omega, arm_torque(theta, omega, alpha, truth))
    return ident


def test_a_persistently_exciting_motion_identifies_every_parameter():
    # The truth is 30 % off the nominal in every entry, in both directions.
    # Coulomb's sign(w) and the viscous w are 90 % correlated on a sine, so the prior
    # holds that pair back longer; its error still shrinks with time.
    # A wide prior: the estimator itself, not the default prior on J, is under test here.
    truth = (1.3 * NOMINAL[0], 0.7 * NOMINAL[1], 1.3 * NOMINAL[2], 0.7 * NOMINAL[3])
    ident = identify(truth, prior=WIDE)
    errors = [e / v - 1.0 for e, v in zip(ident.estimates(), truth, strict=True)]
    assert abs(errors[0]) < 0.01 and abs(errors[1]) < 0.01, errors
    assert abs(errors[2]) < 0.1 and abs(errors[3]) < 0.1, errors
    assert ident.updates > 5000
    assert abs(ident.last_error) < 1.0  # [N m]
    longer = identify(truth, duration=120.0, prior=WIDE)
    later = [e / v - 1.0 for e, v in zip(longer.estimates(), truth, strict=True)]
    assert abs(later[2]) < 0.7 * abs(errors[2]) and abs(later[3]) < 0.7 * abs(errors[3])


def test_the_thesis_sine_identifies_the_combination_and_keeps_the_rest_near_the_prior():
    # On 10 deg sin(t) about the hanging angle J alpha and mgl sin(theta - theta_h) are
    # collinear to 0.5 %: mgl - J (per rad of swing) is identified, J + 10 mgl is not.
    truth = (1.3 * NOMINAL[0], 1.3 * NOMINAL[1], NOMINAL[2], NOMINAL[3])
    ident = identify(truth, excite=False)
    j, mgl, _, _ = ident.estimates()
    assert mgl - j == pytest.approx(truth[1] - truth[0], rel=0.02)
    # The unexcited direction stays with the prior: J, held to 10 %, barely moves.
    assert abs(j / NOMINAL[0] - 1.0) < 0.1


def test_without_motion_nothing_is_learnt():
    ident = ArmIdentifier(NOMINAL, HANGING, EPS, 2.0 * math.pi, 1e-3, 10, PRIOR, 60.0)
    for _ in range(20000):
        ident.update(HANGING, 0.0, 0.0)
    assert ident.ratios == pytest.approx([1.0, 1.0, 1.0, 1.0], abs=1e-9)


def test_a_restart_keeps_the_estimate_and_empties_the_filters():
    truth = (1.3 * NOMINAL[0], 1.3 * NOMINAL[1], NOMINAL[2], NOMINAL[3])
    ident = identify(truth, duration=10.0)
    ratios, covariance, updates = list(ident.ratios), ident.covariance, ident.updates
    ident.restart()
    for _ in range(100):  # fewer ticks than the filters need to settle: no update
        ident.update(HANGING + 0.3, 0.0, 500.0)
    assert ident.ratios == ratios and ident.covariance == covariance
    assert ident.updates == updates


def test_one_least_squares_update_is_the_bayesian_one():
    # x1 = x0 + P0 phi e / (sigma^2 + phi^T P0 phi), P1 = P0 - P0 phi phi^T P0 / (...),
    # with P0 = diag(prior)^2 and sigma = 60 N m.
    ident = ArmIdentifier(NOMINAL, HANGING, EPS, 2.0 * math.pi, 1e-3, 10, PRIOR, 60.0)
    k = 0
    while ident.updates == 0:
        t = k * 1e-3
        theta = HANGING + 0.2 * math.sin(t)
        ident.update(theta, 0.2 * math.cos(t), 500.0 * math.sin(t) + 300.0)
        k += 1
    phi = ident.regressor()
    x0 = [1.0] * 4
    p0 = [p * p for p in PRIOR]
    error = ident.last_error
    denominator = 60.0 ** 2 + sum(p0[i] * phi[i] * phi[i] for i in range(4))
    for i in range(4):
        assert ident.ratios[i] == pytest.approx(x0[i] + p0[i] * phi[i] * error / denominator,
                                                rel=1e-12)
        for j in range(4):
            expected = (p0[i] if i == j else 0.0) - p0[i] * phi[i] * p0[j] * phi[j] / denominator
            assert ident.covariance[i][j] == pytest.approx(expected, rel=1e-12, abs=1e-18)
