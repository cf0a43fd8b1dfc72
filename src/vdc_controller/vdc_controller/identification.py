"""Least-squares identification of the arm from the pressure torque (``vdc_adaptive``).

Why not the tracking error alone. The P-function laws (2.24) of chapter 3 move each
estimate with its regressor times the velocity error w_r - w. That error is what every
model error leaves in the loop, not a measurement of any one parameter: on the thesis sine
(4.9) the arm swings about its hanging angle, so the gravity regressor
sin(theta - theta_h) ~ A sin t and the inertia regressor alpha_d = -A sin t are
collinear, and the two estimates trade against each other (measured at -30 % load: J 1.44x
and mgl 0.78x of nominal against a truth of 0.71x and 0.72x).

The measurement that separates them. The chamber pressures give the torque the piston
puts on the shaft, tau_p = r f_p = r (A_A p_A - A_B p_B) (3.50), (3.64). The shaft's
equation of motion, the plant's and Appendix A's, is linear in the parameters::

    tau_p = J theta_ddot + mgl sin(theta - theta_h) + T_C tanh(w / w_eps) + b w
          = phi^T theta,   theta = (J, mgl, T_C, b)

(the piston's own inertia, 0.004 kg m^2 against 153, and its seal friction are neglected;
while the spline's gap is crossed both sides are ~0). theta_ddot is not measured, so both
sides pass through the same stable filter H(s) = w_f^2 / (s^2 + 2 w_f s + w_f^2): H commutes
with the linear combination, and H[theta_ddot] = s^2 H[theta] comes from the filter's state
without differentiating the encoder (the state-variable filter of identification
practice)::

    H[tau_p] = J s^2 H[theta] + mgl H[sin(theta - theta_h)] + T_C H[tanh(w / w_eps)]
               + b s H[theta]

Each filter is discretised the same way (semi-implicit Euler at the control period) and
every filtered signal is taken at the same instant (``SecondOrderFilter``), so the discrete
regression holds to O((w T)^2) for the signal's frequencies w.

The estimator is recursive least squares on the normalised parameters x = theta / theta_0
(ratios to the controller's nominal model), with the prior x_0 = 1 of covariance
diag(``prior_std``)^2 and a measurement noise ``torque_noise_std``::

    e = y - phi_n^T x,   k = P phi_n / (sigma^2 + phi_n^T P phi_n)
    x <- x + k e,        P <- P - k phi_n^T P,        phi_n = phi * theta_0

It minimises sum(e^2) / sigma^2 + (x - 1)^T P_0^-1 (x - 1): in a direction the reference
does not excite (J against mgl on the thesis sine) the estimate stays at the prior and only
the excited combination moves. There is no forgetting, so P cannot wind up without
excitation. The estimates the law uses are x theta_0 clipped to the adaptation bounds.
"""

from __future__ import annotations

import math

N_PARAMETERS = 4


class SecondOrderFilter:
    """H(s) = w_f^2 / (s^2 + 2 w_f s + w_f^2), semi-implicit Euler at period ``dt``.

    One ``update(u_k)`` advances x_k -> x_(k+1) with v_(k+1) = v_k + dt a_k and
    x_(k+1) = x_k + dt v_(k+1), a_k = w_f^2 (u_k - x_k) - 2 w_f v_k. v_(k+1) is the slope
    of x over [k, k+1] and a_k the second difference of x centred on k, so the three
    values of the same instant k are ``x`` = x_k, ``velocity`` = (v_k + v_(k+1)) / 2 and
    ``acceleration`` = a_k: H[u], s H[u] and s^2 H[u] at tick k.
    """

    def __init__(self, bandwidth: float, dt: float) -> None:
        self._w = bandwidth
        self._dt = dt
        self.reset()

    def reset(self) -> None:
        """Restart at the next input, at rest."""
        self.x = math.nan
        self.velocity = 0.0
        self.acceleration = 0.0
        self._state = (math.nan, 0.0)

    def update(self, u: float) -> None:
        """Advance one period with input ``u``."""
        x, v = self._state
        if math.isnan(x):
            x = u
        w = self._w
        a = w * w * (u - x) - 2.0 * w * v
        v_next = v + self._dt * a
        self.x, self.velocity, self.acceleration = x, 0.5 * (v + v_next), a
        self._state = (x + self._dt * v_next, v_next)


class ArmIdentifier:
    """Recursive least squares of (J, mgl, T_C, b) from the pressure torque.

    Attributes:
        ratios: the estimate x = theta / theta_0 (module docstring) [-].
        covariance: P, row by row [-].
        last_error: the last prediction error e [N m] (NaN before the first update).
        updates: the number of least-squares updates made.
    """

    def __init__(self, nominal: tuple[float, float, float, float], hanging_angle: float,
                 friction_velocity: float, bandwidth: float, dt: float, decimation: int,
                 prior_std: tuple[float, ...], torque_noise_std: float) -> None:
        """Build the identifier.

        Args:
            nominal: theta_0 = (J [kg m^2], mgl [N m], T_C [N m], b [N m s/rad]).
            hanging_angle: theta_h [rad].
            friction_velocity: w_eps [rad/s].
            bandwidth: w_f of H [rad/s].
            dt: control period [s].
            decimation: one least-squares update every this many periods.
            prior_std: prior standard deviation of each ratio, (J, mgl, T_C, b) [-].
            torque_noise_std: sigma of the filtered torque's error [N m].
        """
        self._nominal = nominal
        self._hanging = hanging_angle
        self._eps = friction_velocity
        self._theta = SecondOrderFilter(bandwidth, dt)
        self._gravity = SecondOrderFilter(bandwidth, dt)
        self._coulomb = SecondOrderFilter(bandwidth, dt)
        self._torque = SecondOrderFilter(bandwidth, dt)
        self._decimation = decimation
        if len(prior_std) != N_PARAMETERS:
            raise ValueError(f'prior_std needs {N_PARAMETERS} entries')
        self._prior = tuple(prior_std)
        self._sigma2 = torque_noise_std * torque_noise_std
        self._settle = int(math.ceil(10.0 / (bandwidth * dt)))  # ten filter time constants
        self.reset()

    def reset(self) -> None:
        """Back to the prior, filters empty."""
        for f in (self._theta, self._gravity, self._coulomb, self._torque):
            f.reset()
        self.ratios = [1.0] * N_PARAMETERS
        prior = self._prior
        self.covariance = [[prior[i] * prior[i] if i == j else 0.0 for j in range(N_PARAMETERS)]
                           for i in range(N_PARAMETERS)]
        self.last_error = math.nan
        self.updates = 0
        self._k = 0

    def restart(self) -> None:
        """Empty the filters after a gap in the data; the estimate and P stay.

        The filters would otherwise see the gap's jump in angle and torque as motion.
        """
        for f in (self._theta, self._gravity, self._coulomb, self._torque):
            f.reset()
        self._k = 0

    def regressor(self) -> tuple[float, ...]:
        """phi_n of the last tick: the filtered regressors times theta_0."""
        j0, g0, c0, b0 = self._nominal
        theta = self._theta
        return (theta.acceleration * j0, self._gravity.x * g0, self._coulomb.x * c0,
                theta.velocity * b0)

    def update(self, theta: float, omega: float, torque: float) -> None:
        """Take one period's angle [rad], velocity estimate [rad/s] and piston torque [N m]."""
        self._theta.update(theta)
        self._gravity.update(math.sin(theta - self._hanging))
        self._coulomb.update(math.tanh(omega / self._eps))
        self._torque.update(torque)
        self._k += 1
        if self._k < self._settle or self._k % self._decimation:
            return
        phi = self.regressor()
        y = self._torque.x
        x = self.ratios
        p = self.covariance
        n = N_PARAMETERS
        error = y - sum(phi[i] * x[i] for i in range(n))
        p_phi = [sum(p[i][j] * phi[j] for j in range(n)) for i in range(n)]
        denominator = self._sigma2 + sum(phi[i] * p_phi[i] for i in range(n))
        if not (math.isfinite(error) and math.isfinite(denominator)):
            return
        gain = [v / denominator for v in p_phi]
        self.ratios = [x[i] + gain[i] * error for i in range(n)]
        self.covariance = [[p[i][j] - gain[i] * p_phi[j] for j in range(n)] for i in range(n)]
        self.last_error = error
        self.updates += 1

    def estimates(self) -> tuple[float, float, float, float]:
        """Theta = x theta_0: (J, mgl, T_C, b) [kg m^2, N m, N m, N m s/rad]."""
        x = self.ratios
        j0, g0, c0, b0 = self._nominal
        return (x[0] * j0, x[1] * g0, x[2] * c0, x[3] * b0)
