"""Adaptation laws identify what they are named after, on plants they were not tuned on.

Each test starts an estimate 30 % off a plant whose true value is known and requires the
closed loop to close at least half of that error within a stated time (issue 11, item 6).
A sign error in a law's update moves the estimate away from the truth and fails here.
"""

import math

import pytest

from hydraulic_plant_sim.params import ARCMIN
from vdc_experiments import closed_loop, config
from vdc_experiments.offline import ProfileSpec, make_profile, make_run
from vdc_experiments.robustness import truth as truth_of

MULTISINE = ProfileSpec('multisine')


def simulate(law_name, duration, controller=None, plant=None, profile=None):
    """Run ``law_name`` (default profile: the thesis sine); return log, law and plant."""
    params = config.plant_params().replace(**(plant or {}))
    reference = make_profile(profile)
    law, rig = make_run(law_name, controller or {}, params, reference, 1e-3)
    return closed_loop.run(law, rig, reference, duration), law, params


# The plant's gap doubled (+-20 arcmin: a worn spline); the estimator was tuned on +-10.
GAP_DEG = 20.0 / 60.0
WORN = {'backlash_right': 20.0 * ARCMIN, 'backlash_left': -20.0 * ARCMIN}


@pytest.mark.parametrize('start', [0.7, 1.3])
def test_the_motion_gap_estimate_closes_half_its_error_in_20_s(start):
    c0 = start * GAP_DEG
    log, law, _ = simulate('vdc_bsi', 20.0, {'motion_bsi.c_r0': c0, 'motion_bsi.c_l0': -c0},
                           WORN)
    motion = law.motion_backlash_inverse
    assert motion.reversals >= 4
    for estimate, truth in zip(motion.c, (GAP_DEG, -GAP_DEG), strict=True):
        assert abs(estimate - truth) <= 0.5 * abs(c0 - GAP_DEG), (motion.c, truth)
    # The logged theta_b ends where the estimator is.
    assert log.theta_b1[-1] == motion.c[0] and log.theta_b3[-1] == motion.c[1]
    assert math.isfinite(motion.last_lost_motion)


def closed_half(start, estimate, truth):
    return abs(estimate - truth) <= 0.5 * abs(start - truth)


HEAVY = {'load_mass': 1.3 * 147.0}  # +30 % load: J x1.29, mgl x1.28


@pytest.mark.parametrize('method', ['least_squares', 'p_function'])
def test_inertia_and_gravity_estimates_close_half_their_error_on_a_heavier_arm(method):
    # Both laws start at the nominal model, 29 % and 28 % below this arm's J and mgl.
    _, law, params = simulate('vdc_adaptive', 60.0 if method == 'p_function' else 20.0,
                              {'adaptation.method': method}, HEAVY, MULTISINE)
    model = config.controller_parameters()
    start = (model['model.inertia'], model['model.gravity_moment'])
    truth = truth_of(params)
    est = law.estimates
    assert closed_half(start[0], est.inertia, truth['inertia']), (est.inertia, truth)
    assert closed_half(start[1], est.gravity_moment, truth['gravity_moment']), (
        est.gravity_moment, truth)


def test_friction_estimates_close_half_their_error():
    # The model's Coulomb and viscous friction start 30 % below the rig's.
    params = config.plant_params()
    start = (0.7 * params.coulomb_torque, 0.7 * params.viscous_friction)
    _, law, _ = simulate('vdc_adaptive', 40.0, {'model.coulomb': start[0],
                                                'model.viscous': start[1]},
                         profile=MULTISINE)
    est = law.estimates
    assert closed_half(start[0], est.coulomb, params.coulomb_torque), est.coulomb
    assert closed_half(start[1], est.viscous, params.viscous_friction), est.viscous


def test_valve_coefficient_estimates_close_half_their_error_when_switched_on():
    # Off by default (docs/derivations.md); switched on, c_p1 and c_n1 (the A side) move
    # to a valve 30 % weaker than the model. The B side's barely move on this reference.
    nominal = config.controller_parameters()['valve.c_p1']
    weak = {name: 0.7 * nominal for name in ('c_p1', 'c_n1', 'c_p2', 'c_n2')}
    rho = [2000.0, 10000.0, 200.0, 10000.0, 0.0, 0.0, 0.0, 1e-17, 1e-17, 1e-17, 1e-17]
    _, law, _ = simulate('vdc_adaptive', 60.0, {'adaptation.rho': rho}, weak)
    est = law.estimates
    assert closed_half(nominal, est.c_p1, 0.7 * nominal), est.c_p1
    assert closed_half(nominal, est.c_n1, 0.7 * nominal), est.c_n1
