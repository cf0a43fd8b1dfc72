"""PID baseline (thesis 4.2, (4.3)-(4.8)) with output clamp, anti-windup and Z-N tuning.

Control law in the actuator space (4.3)-(4.5)::

    e = theta_d - theta,   e_dot = theta_d_dot - theta_dot
    u = k_P e + k_I integral(e) + k_D e_dot,   clamped to [-u_max, u_max]

(4.3) prints "0 =" for "u ="; theta_dot is the Harrison-Stoten estimate (4.1). Anti-windup
is conditional integration: the integral is frozen while the output is saturated and the
error would drive it further into saturation.

Ziegler-Nichols (4.6)-(4.8) from the critical gain k_c and period T_c::

    k_P = k_c / 2,   k_I = 2 k_P / T_c,   k_D = k_P T_c / 8.

Units: SI here (e in rad, u in V). Table 4.1's gains are read as V per degree, because the
resulting velocity-loop gain (about 1.6 1/s at the thesis's 5.33 deg error on the 1 rad/s
sine) is what a 0.1 V/deg gain gives on this valve and actuator; see ``presets.py``.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import ClassVar

from vdc_common.ranges import NON_NEGATIVE, POSITIVE, Range, check_fields
from vdc_controller.errors import ControllerError
from vdc_controller.law import TermSpec
from vdc_controller.signal import HarrisonStotenDerivative
from vdc_controller.types import Reference, Sample, inputs_finite


@dataclass(frozen=True)
class PidGains:
    """PID gains and limits.

    Attributes:
        kp: k_P [V/rad].
        ki: k_I [V/(rad s)].
        kd: k_D [V s/rad].
        u_max: output clamp [V].
    """

    kp: float
    ki: float
    kd: float
    u_max: float = 10.0
    #: Valid range of each field (``validate`` and the node's parameter descriptors).
    RANGES: ClassVar[dict[str, Range]] = {'kp': NON_NEGATIVE, 'ki': NON_NEGATIVE,
                                          'kd': NON_NEGATIVE, 'u_max': POSITIVE}

    def validate(self) -> PidGains:
        """Raise ControllerError for a negative or non-finite gain."""
        check_fields(self, self.RANGES, 'pid.', ControllerError)
        return self

    @classmethod
    def ziegler_nichols(cls, k_c: float, t_c: float, u_max: float = 10.0) -> PidGains:
        """Gains (4.6)-(4.8) from the critical gain [V/rad] and period [s]."""
        if not (k_c > 0.0 and t_c > 0.0):
            raise ControllerError('Ziegler-Nichols needs k_c > 0 and T_c > 0')
        kp = k_c / 2.0
        return cls(kp=kp, ki=2.0 * kp / t_c, kd=kp * t_c / 8.0, u_max=u_max).validate()


#: The PID's own terms in ``ControllerStatus`` (``PidOutput.terms()``), (4.3).
PID_TERMS = (
    TermSpec('p_term', 'V', 'proportional term k_P e, (4.3)'),
    TermSpec('i_term', 'V', 'integral term k_I integral(e), (4.3) with conditional integration'),
    TermSpec('d_term', 'V', 'derivative term k_D e_dot, (4.3) with the velocity of (4.1)'),
)


@dataclass(frozen=True)
class PidOutput:
    """One PID tick: the command and each term [V], the error [rad] and flags.

    Attributes:
        u: command sent to the valve [V].
        u_unclamped: the sum of the terms before the clamp [V].
        p_term, i_term, d_term: the terms of (4.3) [V].
        error: theta_d - theta [rad].
        omega: Harrison-Stoten shaft velocity (4.1) [rad/s].
        saturated: the command was clamped at the valve limit.
    """

    u: float
    u_unclamped: float
    p_term: float
    i_term: float
    d_term: float
    error: float
    omega: float
    saturated: bool

    @property
    def u_d(self) -> float:
        """Command before a backlash inverse: the PID has none, so ``u`` [V]."""
        return self.u

    def terms(self) -> dict[str, float]:
        """``{name: value}`` of ``PID_TERMS``."""
        return {'p_term': self.p_term, 'i_term': self.i_term, 'd_term': self.d_term}


class PidController:
    """Position PID on the shaft angle, (4.3)-(4.5); a ``ControlLaw[PidGains]``."""

    def __init__(self, gains: PidGains, period: float) -> None:
        """Build the law for control period ``period`` [s].

        Raises:
            ControllerError: for an invalid gain or a period that is not > 0.
        """
        self.gains = gains.validate()
        if not period > 0.0:
            raise ControllerError(f'control period = {period!r}: must be > 0')
        self._period = period
        self._hs = HarrisonStotenDerivative()
        self._integral = 0.0

    @property
    def period(self) -> float:
        """The control period T [s], fixed at construction."""
        return self._period

    @property
    def variant(self) -> str:
        """No structural variant: ''."""
        return ''

    def term_specs(self) -> tuple[TermSpec, ...]:
        """``PID_TERMS``."""
        return PID_TERMS

    def reset(self) -> None:
        """Zero the integral and the derivative history."""
        self._integral = 0.0
        self._hs.reset()

    def held(self) -> PidOutput:
        """The fail-safe output of a period without a law update: 0 V, terms NaN."""
        nan = math.nan
        return PidOutput(0.0, 0.0, nan, self.gains.ki * self._integral, nan, nan, nan, False)

    def resume(self) -> None:
        """Restart the derivative window after a gap; the integral stays (no bump).

        The integral did not run while the law was held, so it holds no wind-up; zeroing
        it would step the command by k_I times its value.
        """
        self._hs.reset()

    def retune(self, config: PidGains) -> None:
        """Use new gains from the next period; the integral of the error is kept."""
        self.gains = config.validate()

    def update(self, reference: Reference, sample: Sample) -> PidOutput:
        """Compute the valve command for this period.

        A NaN or infinite input is not used: the output is ``held()`` (0 V) and the integral
        and derivative window do not change.
        """
        if not inputs_finite(reference, sample):
            return self.held()
        g = self.gains
        dt = self._period
        omega = self._hs.update(sample.theta, dt)
        error = reference.theta - sample.theta
        error_dot = reference.omega - omega
        p_term = g.kp * error
        d_term = g.kd * error_dot
        candidate = self._integral + error * dt
        u_raw = p_term + g.ki * candidate + d_term
        saturated = abs(u_raw) > g.u_max
        if not (saturated and error * u_raw > 0.0):
            self._integral = candidate
        i_term = g.ki * self._integral
        u_raw = p_term + i_term + d_term
        u = max(-g.u_max, min(g.u_max, u_raw))
        return PidOutput(u, u_raw, p_term, i_term, d_term, error, omega, abs(u_raw) > g.u_max)


@dataclass(frozen=True)
class ZieglerNicholsResult:
    """Outcome of the ultimate-gain experiment.

    Attributes:
        k_c: critical proportional gain [V/rad].
        t_c: oscillation period at k_c [s].
        gains: the (4.6)-(4.8) PID gains.
        trials: (k_P, peak growth ratio) of every experiment run, in order.
    """

    k_c: float
    t_c: float
    gains: PidGains
    trials: tuple[tuple[float, float], ...]


def oscillation_metrics(t: Sequence[float], y: Sequence[float],
                        hysteresis: float = 0.1) -> tuple[float, float]:
    """Growth ratio of successive peak amplitudes and mean period of an oscillation.

    The signal's mean over the analysed window is removed. A peak is the maximum of the
    deviation over one excursion above +h, an excursion ending when the deviation falls
    below -h, with h = ``hysteresis`` times the largest |deviation|: sensor noise riding on
    the oscillation (or left after it decayed) makes no peaks of its own; the largest is
    taken over the samples so far, so a growing oscillation's small first peaks count.

    Returns:
    (ratio, period); ratio > 1 means a growing oscillation. With fewer than three peaks the
    ratio is 0 (decayed) and the period NaN.
    """
    n = len(y)
    mean = sum(y) / n
    dev = [v - mean for v in y]
    largest = 0.0
    peaks: list[int] = []
    best: int | None = None
    for i, v in enumerate(dev):
        largest = max(largest, abs(v))
        band = hysteresis * largest
        if best is None:
            if v > band:
                best = i
        elif v > dev[best]:
            best = i
        elif v < -band:
            peaks.append(best)
            best = None
    if best is not None and best < n - 1:
        peaks.append(best)
    if len(peaks) < 3 or largest <= 0.0:
        return 0.0, math.nan
    amps = [dev[i] for i in peaks]
    ratios = [amps[i + 1] / amps[i] for i in range(len(amps) - 1)]
    ratio = math.exp(sum(math.log(max(float(r), 1e-12)) for r in ratios) / len(ratios))
    period = float(t[peaks[-1]] - t[peaks[0]]) / (len(peaks) - 1)
    return ratio, period


def find_critical_gain(
    experiment: Callable[[float], tuple[Sequence[float], Sequence[float]]],
    k_low: float,
    k_high: float,
    iterations: int = 12,
    u_max: float = 10.0,
) -> ZieglerNicholsResult:
    """Ziegler-Nichols ultimate-gain search by bisection, as on the rig (4.2).

    Args:
        experiment: runs a P-only closed loop with the given k_P [V/rad] and returns the
            time [s] and output angle [rad] after the transient.
        k_low: a gain whose oscillation decays.
        k_high: a gain whose oscillation grows.
        iterations: bisection steps (the bracket shrinks by 2^iterations).
        u_max: output clamp of the resulting PID [V].

    Raises:
        ControllerError: if the bracket does not contain the stability boundary.
    """
    trials: list[tuple[float, float]] = []

    def growth(k: float) -> tuple[float, float]:
        t, y = experiment(k)
        ratio, period = oscillation_metrics(t, y)
        trials.append((k, ratio))
        return ratio, period

    if growth(k_low)[0] >= 1.0:
        raise ControllerError(f'k_low = {k_low}: oscillation does not decay')
    ratio_high, period = growth(k_high)
    if ratio_high < 1.0:
        raise ControllerError(f'k_high = {k_high}: oscillation does not grow')
    for _ in range(iterations):
        k_mid = math.sqrt(k_low * k_high)
        ratio, mid_period = growth(k_mid)
        if ratio >= 1.0:
            k_high, period = k_mid, mid_period
        else:
            k_low = k_mid
    k_c = math.sqrt(k_low * k_high)
    return ZieglerNicholsResult(k_c, period, PidGains.ziegler_nichols(k_c, period, u_max),
                                tuple(trials))
