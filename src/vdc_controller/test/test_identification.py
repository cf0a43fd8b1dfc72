"""The state-variable filter, the spool model and the arm and hydraulic identifiers against
their equations."""

import math

import pytest

from vdc_controller.identification import (
    ArmIdentifier,
    HydraulicIdentifier,
    SecondOrderFilter,
    SpoolModel,
)
from vdc_controller.valve_inverse import ValveModel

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


def test_the_spool_model_follows_the_second_order_step_response():
    # s'' = w^2 (1 - s) - 2 zeta w s' from rest: s(t) = 1 - e^(-zeta w t) sin(w_d t + acos
    # zeta) / sqrt(1 - zeta^2), w_d = w sqrt(1 - zeta^2).
    zeta, w = 0.7, 2.0 * math.pi * 100.0
    spool = SpoolModel(100.0, zeta, 1e-3)
    w_d = w * math.sqrt(1.0 - zeta * zeta)
    for k in range(1, 30):
        t = k * 1e-3
        exact = 1.0 - (math.exp(-zeta * w * t) * math.sin(w_d * t + math.acos(zeta))
                       / math.sqrt(1.0 - zeta * zeta))
        assert spool.update(1.0) == pytest.approx(exact, abs=1e-9), k
    spool.reset()
    assert spool.position == 0.0 and spool.velocity == 0.0


VALVE = ValveModel()
INV_BETA = 1.0 / 1.2e9
STIFFNESS = 5.0e5


def hydraulic_data(truth, duration, excite=True):
    """Yield (theta, offset, u_f0, f_p) that satisfy (3.50)-(3.51) exactly.

    The shaft swings on a multi-sine; the pressure force is a torque profile / r; the piston
    is at theta + g o + r f_p / k_s with o the inverse's offset (+-c, flipping with the
    torque's sign); the flow the nominal model predicts is u_f0 = u_f / k with
    u_f = (A_A/L_A + A_B/L_B) y_dot + (1/beta) f_p_dot on the true piston.
    """
    k_true, inv_beta_true, g_true = truth
    r = VALVE.transmission_ratio
    c = math.radians(10.0 / 60.0)
    for n in range(int(duration / 1e-3)):
        t = n * 1e-3
        w2 = 2.0 * math.pi * (1.0 if excite else 0.0)
        a2 = math.radians(1.0) if excite else 0.0
        theta = 0.3 + math.radians(10.0) * math.sin(t) + a2 * math.sin(w2 * t)
        omega = math.radians(10.0) * math.cos(t) + a2 * w2 * math.cos(w2 * t)
        torque = 1500.0 * math.sin(t + 0.4) + 300.0 * math.sin(3.0 * t)
        torque_rate = 1500.0 * math.cos(t + 0.4) + 900.0 * math.cos(3.0 * t)
        f_p, f_p_dot = torque / r, torque_rate / r
        # The offset moves between the flanks at 0.5 rad/s, as the motion inverse's does.
        sign = math.tanh(torque / 20.0)
        offset = c * sign
        offset_rate = c * (1.0 - sign * sign) * torque_rate / 20.0
        piston = theta + g_true * offset + f_p / STIFFNESS * r
        piston_rate = omega + g_true * offset_rate + f_p_dot / STIFFNESS * r
        length_a, length_b = VALVE.chamber_lengths(piston)
        a = VALVE.area_a / length_a + VALVE.area_b / length_b
        flow = a * r * piston_rate + inv_beta_true * f_p_dot
        yield theta, offset, flow / k_true, f_p


def identify_hydraulics(truth, duration=60.0, excite=True):
    ident = HydraulicIdentifier(VALVE, INV_BETA, STIFFNESS, 2.0 * math.pi, 1e-3, 10,
                                (0.5, 0.5, 0.5), 2e-5)
    for sample in hydraulic_data(truth, duration, excite):
        ident.update(*sample)
    return ident


def test_the_hydraulic_identifier_finds_valve_gain_compressibility_and_offset():
    # Every ratio 30-50 % off its prior of 1, in both directions.
    truth = (1.3, 1.5 * INV_BETA, 0.7)
    ident = identify_hydraulics(truth)
    k, inv_beta, g = ident.estimates()
    assert k == pytest.approx(1.3, rel=0.01)
    assert inv_beta == pytest.approx(1.5 * INV_BETA, rel=0.03)
    assert g == pytest.approx(0.7, rel=0.05)
    assert ident.updates > 5000
    # The other way round.
    k, inv_beta, g = identify_hydraulics((0.7, 0.7 * INV_BETA, 1.3)).estimates()
    assert (k, inv_beta / INV_BETA, g) == pytest.approx((0.7, 0.7, 1.3), rel=0.05)


def test_the_hydraulic_identifier_learns_nothing_at_rest():
    ident = HydraulicIdentifier(VALVE, INV_BETA, STIFFNESS, 2.0 * math.pi, 1e-3, 10,
                                (0.3, 0.3, 0.5), 2e-5)
    for _ in range(20000):
        ident.update(0.3, 0.003, 0.0, 1.5e5)
    assert ident.ratios == pytest.approx([1.0, 1.0, 1.0], abs=1e-9)


def test_the_hydraulic_potential_is_the_integral_of_the_flow_term():
    # dG/dphi = r (A_A / L_A + A_B / L_B): the regression's left side needs no velocity.
    ident = HydraulicIdentifier(VALVE, INV_BETA, STIFFNESS, 2.0 * math.pi, 1e-3, 10,
                                (0.3, 0.3, 0.5), 2e-5)
    r = VALVE.transmission_ratio
    for phi in (0.0, 0.3, 1.0, 3.0):
        h = 1e-6
        slope = (ident.potential(phi + h) - ident.potential(phi - h)) / (2.0 * h)
        length_a, length_b = VALVE.chamber_lengths(phi)
        assert slope == pytest.approx(r * (VALVE.area_a / length_a + VALVE.area_b / length_b),
                                      rel=1e-6)
