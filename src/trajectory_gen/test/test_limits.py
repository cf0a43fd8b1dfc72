"""Reference limits: start-up refusal of a profile outside them, per-sample clip with bits."""

import math

import pytest
from hypothesis import given
from hypothesis import strategies as st

from trajectory_gen import Chirp, MultiSine, ProfileError, ThesisSine
from trajectory_gen.limits import Limited, ReferenceLimiter, ReferenceLimits, check_profile

LIMITS = ReferenceLimits()


@pytest.mark.parametrize('profile', [ThesisSine(), Chirp(), MultiSine()])
def test_default_profiles_are_inside_the_default_limits(profile):
    check_profile(profile, LIMITS, 120.0, 1e-3)


@pytest.mark.parametrize('profile, words', [
    (ThesisSine(amplitude=1.0), 'reference angle reaches -0.79056 rad at t = 4.712 s'),
    (ThesisSine(amplitude=0.1, frequency=20.0), 'reference velocity reaches'),
    (ThesisSine(amplitude=0.05, frequency=15.0), 'reference acceleration reaches'),
])
def test_a_profile_outside_the_limits_is_refused_with_the_peak(profile, words):
    with pytest.raises(ProfileError, match=words) as info:
        check_profile(profile, LIMITS, 10.0, 1e-3)
    assert 'limits.' in str(info.value) and 'range [' in str(info.value)


@given(theta=st.floats(-10, 10), omega=st.floats(-100, 100), alpha=st.floats(-1e3, 1e3))
def test_limiter_output_is_inside_and_flags_what_it_clipped(theta, omega, alpha):
    limiter = ReferenceLimiter(LIMITS)
    t, w, a, flags = limiter.apply(theta, omega, alpha)
    assert LIMITS.angle_min <= t <= LIMITS.angle_max
    assert abs(w) <= LIMITS.velocity_max and abs(a) <= LIMITS.acceleration_max
    assert bool(flags & Limited.ANGLE) == (t != theta)
    assert bool(flags & Limited.VELOCITY) == (w != omega)
    assert bool(flags & Limited.ACCELERATION) == (a != alpha)
    assert limiter.clipped == (1 if flags else 0)
    if not flags:
        assert (t, w, a) == (theta, omega, alpha)


@pytest.mark.parametrize('changes, words', [
    ({'angle_min': 1.0, 'angle_max': 0.0}, 'angle_min < angle_max'),
    ({'velocity_max': -1.0}, 'limits.velocity_max'),
    ({'acceleration_max': math.inf}, 'limits.acceleration_max'),
])
def test_bad_limits_are_named(changes, words):
    with pytest.raises(ProfileError, match=words):
        ReferenceLimits(**changes).validate()
