"""Backlash model, its inverse and the adaptive inverse of Tao and Kokotovic (thesis 2.11).

Discrete-time backlash (2.36)-(2.37), with the inner branch corrected to hold the previous
output (the thesis prints 0)::

    v_r = u(k-1)/m + c_r,  v_l = u(k-1)/m + c_l
    u(k) = m (v(k) - c_r)  if v(k) > v_r
           m (v(k) - c_l)  if v(k) < v_l
           u(k-1)          otherwise

Backlash inverse (2.57) with theta_b = (m c_r, m, m c_l) (2.55)::

    v(k) = (u_d(k) + theta_b1) / theta_b2   if u_d(k) > u_d(k-1)   (right branch)
           (u_d(k) + theta_b3) / theta_b2   if u_d(k) < u_d(k-1)   (left branch)
           v(k-1)                           otherwise              (branch kept)

Regressor (2.56): omega_b = (chi_r, -v, chi_l), where chi_r / chi_l is 1 on the right /
left branch. On a branch theta_b^T omega_b = -u_d exactly (2.58). The branch is kept as
state; Appendix D recomputes it by comparing floats for equality, and tests Q[1] (its
output) where it means Qest[1] (its input) against zero. Here theta_b2 >= m_1 > 0 by
projection, so the division is always defined.

Adaptive law: the exact discrete-time law implemented, (2.65)-(2.73)::

    xi(k)    = a xi(k-1) + K_AG (1 - a) omega_b(k-1)                 xi = W(D)[omega_b]
    zeta(k)  = a zeta(k-1) + K_AG (1 - a) theta_b(k-1)^T omega_b(k-1)
    delta(k) = theta_b(k)^T xi(k) - zeta(k)                               (2.67)
    kappa(k) = e(k) + delta(k)                                            (2.66)
    g(k)     = Gamma xi(k) kappa(k) / (1 + xi^T xi + delta^2)             (2.72)
    theta_b(k+1) = clip(theta_b(k) - g(k), theta_a, theta_b)        (2.65), (2.71), (2.73)

with e = theta - theta_d the tracking error in degrees (the unit Table 4.1's Gamma and K_AG
were tuned in), W(z) = K_AG (1 - a) / (z - a) a first-order error model with
a = exp(-T / tau_W) (the thesis does not give W(D); K_AG is its gain), Gamma = diag(Omega_i),
0 < Omega_i < 2, and the box (2.68)-(2.70)::

    theta_b1 in [0, m_2 c_r0],  theta_b2 in [m_1, m_2],  theta_b3 in [-m_2 c_l0, 0].

(2.69) prints theta^a_b1 twice and (2.70) theta^a_b3 for the upper bound of theta_b3;
(2.71) adds g where (2.65) subtracts it; the minus sign is the gradient step. The f_b term
of (2.73) is clip(theta_bar) - theta_bar.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import ClassVar

from vdc_common.ranges import NON_NEGATIVE, POSITIVE, Range, check_fields
from vdc_common.units import DEG
from vdc_controller.errors import ControllerError
from vdc_controller.projection import check_bounds, clip

RIGHT = 1
LEFT = -1


def backlash_step(v: float, u_prev: float, m: float, c_r: float, c_l: float) -> float:
    """One step of the discrete backlash BS (2.36)-(2.37): returns u(k)."""
    v_r = u_prev / m + c_r
    v_l = u_prev / m + c_l
    if v > v_r:
        return m * (v - c_r)
    if v < v_l:
        return m * (v - c_l)
    return u_prev


@dataclass(frozen=True)
class BacklashInverseGains:
    """Settings of the adaptive backlash inverse (Table 4.1, 4.4.2).

    Attributes:
        theta_b0: initial (m c_r, m, m c_l) in units of the signal inverted (V for the
            valve placement). 4.4.2 gives (0.05, 0.25, 0.05); the third must be <= 0
            because c_l <= 0 (2.61), so the default is (0.05, 0.25, -0.05).
        m_min, m_max: m_1, m_2 of (2.61) [-].
        c_r_max, c_l_max: c_r0, c_l0 of (2.61), > 0 [signal unit].
        gamma: (Omega_1, Omega_2, Omega_3), each in (0, 2).
        k_ag: K_AG, gain of W(D) [deg per signal unit].
        error_filter_time_constant: tau_W of W(D) [s].
        adapt: update theta_b online.
    """

    theta_b0: tuple[float, float, float] = (0.05, 0.25, -0.05)
    m_min: float = 0.1
    m_max: float = 2.0
    c_r_max: float = 0.5
    c_l_max: float = 0.5
    gamma: tuple[float, float, float] = (0.02, 0.02, 0.02)
    k_ag: float = 0.5
    error_filter_time_constant: float = 0.5
    adapt: bool = True
    #: Valid range of each scalar field, and of each ``gamma`` entry (``validate`` and the
    #: node's descriptors).
    RANGES: ClassVar[dict[str, Range]] = {
        'm_min': POSITIVE, 'm_max': POSITIVE, 'c_r_max': POSITIVE, 'c_l_max': POSITIVE,
        'k_ag': POSITIVE, 'error_filter_time_constant': POSITIVE}
    GAMMA: ClassVar[Range] = Range(0.0, 2.0, lo_open=True, hi_open=True)

    @property
    def lower(self) -> tuple[float, float, float]:
        """theta_a of (2.69)."""
        return (0.0, self.m_min, -self.m_max * self.c_l_max)

    @property
    def upper(self) -> tuple[float, float, float]:
        """theta_b of (2.70)."""
        return (self.m_max * self.c_r_max, self.m_max, 0.0)

    def validate(self) -> BacklashInverseGains:
        """Raise ControllerError naming the first invalid setting and its range."""
        check_fields(self, self.RANGES, 'bsi.', ControllerError)
        if self.m_min > self.m_max:
            raise ControllerError('bsi.m_min must not exceed bsi.m_max')
        if len(self.gamma) != 3 or len(self.theta_b0) != 3:
            raise ControllerError('bsi.gamma and bsi.theta_b0 need three entries')
        for i, omega in enumerate(self.gamma):
            self.GAMMA.check(f'bsi.gamma[{i}]', omega, ControllerError)
        bounds = zip(self.theta_b0, self.lower, self.upper, strict=True)
        for i, (init, lo, hi) in enumerate(bounds):
            check_bounds(f'bsi.theta_b0[{i}]', init, lo, hi)
        return self


def normalized_gradient_step(theta: list[float], xi: list[float], zeta: float,
                             error: float, gamma: tuple[float, ...],
                             lower: tuple[float, ...], upper: tuple[float, ...]) -> list[float]:
    """One update of (2.65)-(2.73) for any number of parameters.

    delta = theta^T xi - zeta (2.67), kappa = e + delta (2.66),
    theta_new = clip(theta - Gamma xi kappa / (1 + xi^T xi + delta^2), lower, upper).

    A step that is not a number (a NaN or an infinity on both sides of the ratio) leaves
    that entry where it is, so theta stays inside its box under any input.
    """
    n = len(theta)
    delta = sum(theta[i] * xi[i] for i in range(n)) - zeta
    kappa = error + delta
    norm = 1.0 + sum(x * x for x in xi) + delta * delta
    out = []
    for i in range(n):
        candidate = theta[i] - gamma[i] * xi[i] * kappa / norm
        out.append(theta[i] if math.isnan(candidate) else clip(candidate, lower[i], upper[i]))
    return out


class AdaptiveBacklashInverse:
    """v = BSI(u_d) with the normalised-gradient update of theta_b (module docstring).

    Attributes:
        gains: the settings in force.
        period: the control period T [s] (the pole a = exp(-T / tau_W) of W(D)).
        theta_b: the estimate (m c_r, m, m c_l) [signal unit, -, signal unit].
        branch: ``RIGHT`` or ``LEFT``, the branch of the last inverse.
        v: the last compensated signal v(k).
        omega_b: the regressor (2.56) of the last inverse.
    """

    theta_b: list[float]
    branch: int
    v: float
    omega_b: tuple[float, float, float]
    _u_d_prev: float | None
    _xi: list[float]
    _zeta: float
    _theta_used: tuple[float, float, float]

    def __init__(self, gains: BacklashInverseGains, period: float) -> None:
        self.gains = gains.validate()
        if not period > 0.0:
            raise ControllerError(f'control period = {period!r}: must be > 0')
        self.period = period
        self._a = math.exp(-period / gains.error_filter_time_constant)
        self.reset()

    def retune(self, gains: BacklashInverseGains) -> None:
        """Use new (validated) gains from now on, keeping theta_b projected into its box."""
        self.gains = gains.validate()
        self._a = math.exp(-self.period / gains.error_filter_time_constant)
        self.theta_b = [clip(v, lo, hi) for v, lo, hi in
                        zip(self.theta_b, gains.lower, gains.upper, strict=True)]

    def reset(self) -> None:
        """Back to theta_b0, right branch, empty filters."""
        self.theta_b = list(self.gains.theta_b0)
        self.branch = RIGHT
        self._u_d_prev = None
        self.v = 0.0
        self.omega_b = (1.0, 0.0, 0.0)
        self._xi = [0.0, 0.0, 0.0]
        self._zeta = 0.0
        th1, th2, th3 = self.theta_b
        self._theta_used = (th1, th2, th3)

    def inverse(self, u_d: float) -> float:
        """Compensated signal v(k) for the desired u_d(k), (2.57)."""
        th1, th2, th3 = self.theta_b
        prev = self._u_d_prev
        if prev is None or u_d > prev:
            self.branch = RIGHT
            self.v = (u_d + th1) / th2
        elif u_d < prev:
            self.branch = LEFT
            self.v = (u_d + th3) / th2
        self._u_d_prev = u_d
        chi_r = 1.0 if self.branch == RIGHT else 0.0
        self.omega_b = (chi_r, -self.v, 1.0 - chi_r)
        self._theta_used = (th1, th2, th3)
        return self.v

    def adapt(self, error_deg: float) -> None:
        """Update theta_b with the tracking error e = theta - theta_d [deg] of this tick."""
        xi = self._xi
        if self.gains.adapt:
            self.theta_b = normalized_gradient_step(
                self.theta_b, xi, self._zeta, error_deg, self.gains.gamma, self.gains.lower,
                self.gains.upper)
        a = self._a
        b = self.gains.k_ag * (1.0 - a)
        w = self.omega_b
        used = self._theta_used
        self._xi = [a * xi[i] + b * w[i] for i in range(3)]
        self._zeta = a * self._zeta + b * (used[0] * w[0] + used[1] * w[1] + used[2] * w[2])


@dataclass(frozen=True)
class MotionBacklashGains:
    """Backlash inverse placed on the motion signals (the option next to the thesis's).

    Attributes:
        c_r0, c_l0: initial gap estimates c_r >= 0, c_l <= 0 [deg] (4.4.2: 20' total at
            most, so +-10').
        c_max: bound on |c_r| and |c_l| [deg] (the c_r0, c_l0 of (2.61)).
        gamma: (Omega_r, Omega_l), each in (0, 2).
        k_ag: gain of the error model W(D) [-] (piston angle error to shaft angle error).
        error_filter_time_constant: tau_W [s].
        max_rate: traverse speed of the piston offset [rad/s].
        torque_hysteresis: band around zero torque with no flank change [N m].
        adapt: update the gap estimates online.
    """

    c_r0: float = 10.0 / 60.0
    c_l0: float = -10.0 / 60.0
    c_max: float = 1.0 / 3.0
    gamma: tuple[float, float] = (2.0e-4, 2.0e-4)
    k_ag: float = 0.5
    error_filter_time_constant: float = 0.05
    max_rate: float = 0.5
    torque_hysteresis: float = 5.0
    adapt: bool = True
    #: Valid range of each scalar field, and of each ``gamma`` entry (``validate`` and the
    #: node's descriptors).
    RANGES: ClassVar[dict[str, Range]] = {
        'c_max': POSITIVE, 'k_ag': POSITIVE, 'error_filter_time_constant': POSITIVE,
        'max_rate': POSITIVE, 'torque_hysteresis': NON_NEGATIVE}
    GAMMA: ClassVar[Range] = Range(0.0, 2.0, lo_open=True, hi_open=True)

    def validate(self) -> MotionBacklashGains:
        """Raise ControllerError naming an invalid setting and its range."""
        check_fields(self, self.RANGES, 'motion_bsi.', ControllerError)
        check_bounds('motion_bsi.c_r0', self.c_r0, 0.0, self.c_max)
        check_bounds('motion_bsi.c_l0', self.c_l0, -self.c_max, 0.0)
        if len(self.gamma) != 2:
            raise ControllerError('motion_bsi.gamma needs two entries')
        for i, omega in enumerate(self.gamma):
            self.GAMMA.check(f'motion_bsi.gamma[{i}]', omega, ControllerError)
        return self


class MotionBacklashInverse:
    """Backlash inverse on the piston motion, with the gap estimates adapted by (2.65).

    The plant's backlash sits between piston and shaft, and the encoder is on the shaft.
    To move the shaft as u_d = theta_d asks, the piston must lead it by c_r while it
    pushes positively and by c_l while it pushes negatively: v = u_d + c_r or u_d + c_l
    (2.57 with m = 1, a rigid spline). Which flank carries the load is decided by the sign
    of the required torque (for a gravity-loaded arm it is not the direction of motion that
    (2.57) keys on), with a hysteresis band. The offset o = v - u_d moves to the new gap at
    ``max_rate``; its rate o_dot is what the VDC feeds forward as flow.

    Adaptation: (2.65)-(2.73) with m = 1 known, so theta_b2 and the -v entry of omega_b drop
    out; theta = (c_r, c_l) [deg], regressor (chi_r, chi_l), e = theta - theta_d [deg],
    W(z) = K_AG (1 - a) / (z - a), box [0, c_max] x [-c_max, 0].

    Attributes:
        gains: the settings in force.
        period: the control period T [s].
        c: the gap estimates (c_r, c_l) [deg].
        flank: ``RIGHT``, ``LEFT`` or 0 (none yet), the flank that carries the load.
        offset: the piston lead o = v - u_d [rad].
    """

    c: list[float]
    flank: int
    offset: float
    _chi: tuple[float, float]
    _xi: list[float]
    _zeta: float

    def __init__(self, gains: MotionBacklashGains, period: float) -> None:
        self.gains = gains.validate()
        if not period > 0.0:
            raise ControllerError(f'control period = {period!r}: must be > 0')
        self.period = period
        self.retune(gains)
        self.reset()

    def retune(self, gains: MotionBacklashGains) -> None:
        """Use new (validated) gains from now on, keeping the gaps projected into the box."""
        self.gains = gains.validate()
        self._a = math.exp(-self.period / gains.error_filter_time_constant)
        self._lower = (0.0, -gains.c_max)
        self._upper = (gains.c_max, 0.0)
        if hasattr(self, 'c'):
            self.c = [clip(v, lo, hi) for v, lo, hi in
                      zip(self.c, self._lower, self._upper, strict=True)]

    def reset(self) -> None:
        """Initial gaps, no flank, zero offset, empty filters."""
        self.c = [self.gains.c_r0, self.gains.c_l0]
        self.flank = 0
        self.offset = 0.0
        self._chi = (0.0, 0.0)
        self._xi = [0.0, 0.0]
        self._zeta = 0.0

    @property
    def theta_b(self) -> tuple[float, float, float]:
        """(m c_r, m, m c_l) with m = 1 [deg, -, deg], comparable with (2.55)."""
        return (self.c[0], 1.0, self.c[1])

    def offset_rate(self, tau_required: float) -> float:
        """Advance the piston offset toward the loaded flank's gap; return o_dot [rad/s]."""
        g = self.gains
        dt = self.period
        if tau_required > g.torque_hysteresis:
            self.flank = RIGHT
        elif tau_required < -g.torque_hysteresis:
            self.flank = LEFT
        if self.flank == RIGHT:
            target = self.c[0] * DEG
        elif self.flank == LEFT:
            target = self.c[1] * DEG
        else:
            target = 0.0
        limit = g.max_rate * dt
        step = max(-limit, min(limit, target - self.offset))
        self.offset += step
        self._chi = (1.0 if self.flank == RIGHT else 0.0, 1.0 if self.flank == LEFT else 0.0)
        return step / dt

    def adapt(self, error_deg: float) -> None:
        """Update (c_r, c_l) with the tracking error e = theta - theta_d [deg]."""
        xi = self._xi
        used = (self.c[0], self.c[1])
        if self.gains.adapt:
            self.c = normalized_gradient_step(self.c, xi, self._zeta, error_deg,
                                              self.gains.gamma, self._lower, self._upper)
        a = self._a
        b = self.gains.k_ag * (1.0 - a)
        chi = self._chi
        self._xi = [a * xi[0] + b * chi[0], a * xi[1] + b * chi[1]]
        self._zeta = a * self._zeta + b * (used[0] * chi[0] + used[1] * chi[1])
