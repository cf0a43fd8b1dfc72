"""Adaptation laws identify what they are named after, on plants they were not tuned on.

Each test starts an estimate 30 % off a plant whose true value is known and requires the
closed loop to close at least half of that error within a stated time (issue 11, item 6).
A sign error in a law's update moves the estimate away from the truth and fails here.
"""

import math

import pytest

from hydraulic_plant_sim import HydraulicPlant
from hydraulic_plant_sim.params import ARCMIN
from vdc_controller import registry
from vdc_experiments import closed_loop, config


def simulate(law_name, duration, controller=None, plant=None):
    """Run ``law_name`` on the thesis sine; return the log and the law (its final state)."""
    flat = {**config.controller_parameters(), **(controller or {})}
    law = registry.make_law(law_name, flat, 1e-3)
    profile = config.reference_profile()
    params = config.plant_params().replace(**(plant or {}))
    rig = HydraulicPlant(params, theta0=profile(0.0)[0], period=1e-3)
    return closed_loop.run(law, rig, profile, duration), law


# The plant's gap doubled (+-20 arcmin: a worn spline); the estimator was tuned on +-10.
GAP_DEG = 20.0 / 60.0
WORN = {'backlash_right': 20.0 * ARCMIN, 'backlash_left': -20.0 * ARCMIN}


@pytest.mark.parametrize('start', [0.7, 1.3])
def test_the_motion_gap_estimate_closes_half_its_error_in_20_s(start):
    c0 = start * GAP_DEG
    log, law = simulate('vdc_bsi', 20.0, {'motion_bsi.c_r0': c0, 'motion_bsi.c_l0': -c0},
                        WORN)
    motion = law.motion_backlash_inverse
    assert motion.reversals >= 4
    for estimate, truth in zip(motion.c, (GAP_DEG, -GAP_DEG), strict=True):
        assert abs(estimate - truth) <= 0.5 * abs(c0 - GAP_DEG), (motion.c, truth)
    # The logged theta_b ends where the estimator is.
    assert log.theta_b1[-1] == motion.c[0] and log.theta_b3[-1] == motion.c[1]
    assert math.isfinite(motion.last_lost_motion)
