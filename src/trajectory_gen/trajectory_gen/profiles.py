"""Reference profiles: pure functions of time returning (theta_d, theta_d_dot, theta_d_ddot).

Every profile is a frozen dataclass with ``validate()`` and ``__call__(t)``; angles in rad,
time in s. Derivatives are analytic, so a controller's feed-forward sees no differentiation
noise.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import ClassVar, Protocol

from vdc_common.ranges import Range, check_fields
from vdc_common.units import DEG


class ProfileError(ValueError):
    """A profile parameter is invalid; the message names it and its allowed range."""


class Profile(Protocol):
    """A reference: t [s] -> (theta [rad], omega [rad/s], alpha [rad/s^2])."""

    def __call__(self, t: float) -> tuple[float, float, float]: ...  # noqa: D102

    def validate(self) -> Profile: ...  # noqa: D102


def _require(condition: bool, message: str) -> None:
    if not condition:
        raise ProfileError(message)


def _finite(*values: float) -> bool:
    return all(math.isfinite(v) for v in values)


#: ``> 0`` and ``>= 0`` of a profile field, checked after all its values were found finite.
POSITIVE = Range(0.0, lo_open=True, finite_word=False)
NON_NEGATIVE = Range(0.0, finite_word=False)


@dataclass(frozen=True)
class ThesisSine:
    """theta_d = A sin(w t + phase) + bias, (4.9): 10 deg sin(1 t) + 12 deg by default.

    Attributes:
        amplitude: A [rad].
        bias: [rad].
        frequency: w [rad/s].
        phase: [rad].
    """

    amplitude: float = 10.0 * DEG
    bias: float = 12.0 * DEG
    frequency: float = 1.0
    phase: float = 0.0
    #: Valid range of each field with one (``validate`` and the node's descriptors).
    RANGES: ClassVar[dict[str, Range]] = {'amplitude': NON_NEGATIVE, 'frequency': POSITIVE}

    def validate(self) -> ThesisSine:
        """Raise ProfileError for a non-finite value or a negative amplitude/frequency."""
        _require(_finite(self.amplitude, self.bias, self.frequency, self.phase),
                 'sine: every parameter must be finite')
        check_fields(self, self.RANGES, 'sine.', ProfileError)
        return self

    def __call__(self, t: float) -> tuple[float, float, float]:
        """Evaluate at ``t`` [s]."""
        w = self.frequency
        arg = w * t + self.phase
        s = math.sin(arg)
        return (self.bias + self.amplitude * s, self.amplitude * w * math.cos(arg),
                -self.amplitude * w * w * s)


@dataclass(frozen=True)
class Step:
    """theta_d = initial for t < t_step, final afterwards (derivatives zero).

    Attributes:
        initial, final: [rad].
        t_step: [s].
    """

    initial: float = 12.0 * DEG
    final: float = 17.0 * DEG
    t_step: float = 1.0
    #: Valid range of each field with one (``validate`` and the node's descriptors).
    RANGES: ClassVar[dict[str, Range]] = {'t_step': NON_NEGATIVE}

    def validate(self) -> Step:
        """Raise ProfileError for a non-finite value or t_step < 0."""
        _require(_finite(self.initial, self.final, self.t_step), 'step: values must be finite')
        check_fields(self, self.RANGES, 'step.', ProfileError)
        return self

    def __call__(self, t: float) -> tuple[float, float, float]:
        """Evaluate at ``t`` [s]."""
        return (self.initial if t < self.t_step else self.final, 0.0, 0.0)


@dataclass(frozen=True)
class SmoothStep:
    """Quintic rest-to-rest move: s = 10 tau^3 - 15 tau^4 + 6 tau^5, tau = (t - t0) / T.

    Attributes:
        initial, final: [rad].
        t_start: t0 [s].
        duration: T [s].
    """

    initial: float = 12.0 * DEG
    final: float = 17.0 * DEG
    t_start: float = 1.0
    duration: float = 2.0
    #: Valid range of each field with one (``validate`` and the node's descriptors).
    RANGES: ClassVar[dict[str, Range]] = {'t_start': NON_NEGATIVE, 'duration': POSITIVE}

    def validate(self) -> SmoothStep:
        """Raise ProfileError for a non-finite value, t_start < 0 or duration <= 0."""
        _require(_finite(self.initial, self.final, self.t_start, self.duration),
                 'smooth_step: values must be finite')
        check_fields(self, self.RANGES, 'smooth_step.', ProfileError)
        return self

    def __call__(self, t: float) -> tuple[float, float, float]:
        """Evaluate at ``t`` [s]."""
        tau = (t - self.t_start) / self.duration
        delta = self.final - self.initial
        if tau <= 0.0:
            return (self.initial, 0.0, 0.0)
        if tau >= 1.0:
            return (self.final, 0.0, 0.0)
        s = tau**3 * (10.0 - 15.0 * tau + 6.0 * tau * tau)
        ds = 30.0 * tau * tau * (1.0 - tau) ** 2
        dds = 60.0 * tau * (1.0 - tau) * (1.0 - 2.0 * tau)
        big_t = self.duration
        return (self.initial + delta * s, delta * ds / big_t, delta * dds / big_t**2)


@dataclass(frozen=True)
class Chirp:
    """Linear chirp about a bias: A sin(phi(t)), phi = 2 pi (f0 t + (f1 - f0) t^2 / (2 T)).

    The frequency sweeps from f0 to f1 over T and stays at f1 afterwards.

    Attributes:
        amplitude: A [rad].
        bias: [rad].
        f0, f1: start and end frequency [Hz].
        sweep_time: T [s].
    """

    amplitude: float = 2.0 * DEG
    bias: float = 12.0 * DEG
    f0: float = 0.1
    f1: float = 2.0
    sweep_time: float = 60.0
    #: Valid range of each field with one (``validate`` and the node's descriptors).
    RANGES: ClassVar[dict[str, Range]] = {'amplitude': NON_NEGATIVE, 'f0': POSITIVE,
                                          'f1': POSITIVE, 'sweep_time': POSITIVE}

    def validate(self) -> Chirp:
        """Raise ProfileError for non-finite values or non-positive frequencies/time."""
        _require(_finite(self.amplitude, self.bias, self.f0, self.f1, self.sweep_time),
                 'chirp: values must be finite')
        check_fields(self, self.RANGES, 'chirp.', ProfileError)
        return self

    def __call__(self, t: float) -> tuple[float, float, float]:
        """Evaluate at ``t`` [s]."""
        big_t = self.sweep_time
        rate = (self.f1 - self.f0) / big_t
        if t <= big_t:
            phase = 2.0 * math.pi * (self.f0 * t + 0.5 * rate * t * t)
            freq = 2.0 * math.pi * (self.f0 + rate * t)
            dfreq = 2.0 * math.pi * rate
        else:
            phase_end = 2.0 * math.pi * (self.f0 * big_t + 0.5 * rate * big_t * big_t)
            phase = phase_end + 2.0 * math.pi * self.f1 * (t - big_t)
            freq = 2.0 * math.pi * self.f1
            dfreq = 0.0
        a = self.amplitude
        s = math.sin(phase)
        c = math.cos(phase)
        return (self.bias + a * s, a * freq * c, a * (dfreq * c - freq * freq * s))


@dataclass(frozen=True)
class MultiSine:
    """Sum of sines about a bias: sum_i A_i sin(2 pi f_i t + phi_i).

    Attributes:
        amplitudes: A_i [rad].
        frequencies: f_i [Hz].
        phases: phi_i [rad].
        bias: [rad].
    """

    amplitudes: tuple[float, ...] = (10.0 * DEG, 1.0 * DEG)
    frequencies: tuple[float, ...] = (0.5 / math.pi, 1.0)
    phases: tuple[float, ...] = (0.0, 0.0)
    bias: float = 12.0 * DEG

    def validate(self) -> MultiSine:
        """Raise ProfileError for mismatched lengths or invalid entries."""
        n = len(self.amplitudes)
        _require(n > 0, 'multisine needs at least one component')
        _require(len(self.frequencies) == n and len(self.phases) == n,
                 'multisine.amplitudes, frequencies and phases must have equal lengths')
        _require(_finite(self.bias, *self.amplitudes, *self.frequencies, *self.phases),
                 'multisine: values must be finite')
        _require(all(a >= 0.0 for a in self.amplitudes), 'multisine amplitudes must be >= 0')
        _require(all(f > 0.0 for f in self.frequencies), 'multisine frequencies must be > 0')
        return self

    def __call__(self, t: float) -> tuple[float, float, float]:
        """Evaluate at ``t`` [s]."""
        theta = self.bias
        omega = 0.0
        alpha = 0.0
        for a, f, ph in zip(self.amplitudes, self.frequencies, self.phases, strict=False):
            w = 2.0 * math.pi * f
            s = math.sin(w * t + ph)
            theta += a * s
            omega += a * w * math.cos(w * t + ph)
            alpha -= a * w * w * s
        return (theta, omega, alpha)


PROFILES: dict[str, Callable[..., Profile]] = {
    'sine': ThesisSine,
    'step': Step,
    'smooth_step': SmoothStep,
    'chirp': Chirp,
    'multisine': MultiSine,
}


def make_profile(kind: str, **params: object) -> Profile:
    """Build and validate a profile by name (``PROFILES`` keys).

    Raises:
        ProfileError: for an unknown kind, an unknown parameter or an invalid value.
    """
    if kind not in PROFILES:
        raise ProfileError(f'profile {kind!r} unknown; choose one of {sorted(PROFILES)}')
    cls = PROFILES[kind]
    try:
        profile = cls(**params)
    except TypeError as exc:
        raise ProfileError(f'{kind}: {exc}') from None
    return profile.validate()
