"""Profiles: analytic derivatives, thesis values, validation."""

import math

import numpy as np
import pytest

from trajectory_gen import (
    PROFILES,
    Chirp,
    MultiSine,
    ProfileError,
    SmoothStep,
    Step,
    ThesisSine,
    make_profile,
)
from vdc_common.units import DEG

SMOOTH = [ThesisSine(), SmoothStep(), Chirp(), MultiSine()]


def test_thesis_sine_4_9():
    p = ThesisSine().validate()
    assert p(0.0) == pytest.approx((12 * DEG, 10 * DEG, 0.0))
    assert p(math.pi / 2)[0] == pytest.approx(22 * DEG)
    assert p(3 * math.pi / 2)[0] == pytest.approx(2 * DEG)


@pytest.mark.parametrize('profile', SMOOTH, ids=lambda p: type(p).__name__)
def test_derivatives_match_finite_differences(profile):
    h = 1e-5
    for t in np.linspace(0.05, 70.0, 97):
        th, om, al = profile(t)
        th_p, om_p, _ = profile(t + h)
        th_m, om_m, _ = profile(t - h)
        assert om == pytest.approx((th_p - th_m) / (2 * h), rel=1e-5, abs=1e-8)
        assert al == pytest.approx((om_p - om_m) / (2 * h), rel=1e-4, abs=1e-6)


def test_smooth_step_is_rest_to_rest():
    p = SmoothStep(initial=0.1, final=0.3, t_start=1.0, duration=2.0).validate()
    assert p(0.5) == (0.1, 0.0, 0.0)
    assert p(3.5) == (0.3, 0.0, 0.0)
    mid = p(2.0)
    assert mid[0] == pytest.approx(0.2)
    assert mid[1] == pytest.approx(0.2 * 30 * 0.25 * 0.25 / 2.0)  # 15/8 * delta / T
    for t in (1.0 + 1e-9, 3.0 - 1e-9):
        assert abs(p(t)[1]) < 1e-9 and abs(p(t)[2]) < 1e-6


def test_step():
    p = Step(initial=0.1, final=0.2, t_step=1.0).validate()
    assert p(0.999)[0] == 0.1 and p(1.0)[0] == 0.2


def test_chirp_reaches_its_final_frequency():
    p = Chirp(amplitude=1.0, bias=0.0, f0=0.1, f1=2.0, sweep_time=10.0).validate()
    # After the sweep the speed amplitude is A * 2 pi f1.
    speeds = [abs(p(t)[1]) for t in np.linspace(11.0, 13.0, 4001)]
    assert max(speeds) == pytest.approx(2 * math.pi * 2.0, rel=1e-3)


@pytest.mark.parametrize('kind, params, words', [
    ('sine', {'frequency': 0.0}, 'frequency'),
    ('sine', {'amplitude': -1.0}, 'amplitude'),
    ('smooth_step', {'duration': 0.0}, 'duration'),
    ('chirp', {'f0': -1.0}, 'f0'),
    ('multisine', {'amplitudes': (1.0,), 'frequencies': (1.0, 2.0), 'phases': (0.0,)},
     'equal lengths'),
    ('step', {'t_step': math.nan}, 'finite'),
    ('sine', {'amplitud': 1.0}, 'amplitud'),
    ('spiral', {}, 'unknown'),
])
def test_invalid_parameters_are_refused(kind, params, words):
    with pytest.raises(ProfileError, match=words):
        make_profile(kind, **params)


def test_every_profile_is_registered():
    assert set(PROFILES) == {'sine', 'step', 'smooth_step', 'chirp', 'multisine'}
