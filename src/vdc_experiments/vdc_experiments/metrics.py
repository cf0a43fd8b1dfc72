"""Tracking metrics, including the normalising performance indicator mu (4.8).

(4.8) prints mu = max|theta_d - theta| / max|theta|, but the thesis evaluates it with the
maximum *velocity* (5.3319 deg / 57.2958 deg/s = 0.0931 s), which is what makes mu a time
and what Zhu's indicator means. 57.2958 deg/s is 1 rad/s: the thesis divided by the sine's
angular frequency in deg/s, although the 10 deg sin(t) reference peaks at 10 deg/s. Both are
reported, labelled:

* ``mu_s``: steady max|e| [deg] / max|theta_dot| [deg/s] of the measured motion;
* ``mu_thesis_s``: steady max|e| [deg] / 57.2958 deg/s, the thesis's arithmetic.

mu uses the steady window (the last ``steady_window`` seconds), as the thesis did for its
VDC+BSI figure, so that start-up transients and adaptation do not enter it.
"""

from __future__ import annotations

import math

import numpy as np

from vdc_common.runlog import Array
from vdc_common.units import RAD2DEG

THESIS_VELOCITY_DEG_S = 57.2958


def measured_velocity(t: Array, theta: Array, half_window: float = 0.1) -> Array:
    """Shaft velocity [rad/s] from the quantised angle: central difference over +-0.1 s.

    One encoder count over 0.2 s is 0.44 deg/s, against 10 deg/s of motion; a
    per-sample derivative would report quantisation spikes instead of the motion.
    """
    if len(t) < 3:
        return np.zeros_like(theta)
    dt = float(np.median(np.diff(t)))
    n = max(1, int(round(half_window / dt)))
    velocity = np.zeros_like(theta)
    if len(theta) > 2 * n:
        velocity[n:-n] = (theta[2 * n:] - theta[:-2 * n]) / (2 * n * dt)
        velocity[:n] = velocity[n]
        velocity[-n:] = velocity[-n - 1]
    return velocity


def tracking_metrics(t: Array, theta_d: Array, theta: Array, saturated: Array,
                     steady_window: float = 20.0) -> dict[str, float]:
    """The comparison metrics of one run.

    Args:
        t: time [s].
        theta_d: reference angle [rad].
        theta: measured angle [rad].
        saturated: 1 where the command was clamped at the valve limit.
        steady_window: length of the final window for the steady metrics [s].

    Returns:
        ``max_abs_error_deg``, ``steady_max_abs_error_deg``, ``rms_error_deg`` (steady),
        ``mu_s``, ``mu_thesis_s``, ``max_velocity_deg_s`` and
        ``valve_saturation_fraction``.
    """
    error_deg = (theta_d - theta) * RAD2DEG
    steady = t >= (t[-1] - steady_window)
    steady_max = float(np.max(np.abs(error_deg[steady])))
    velocity = measured_velocity(t, theta) * RAD2DEG
    max_velocity = float(np.max(np.abs(velocity[steady])))
    return {
        'max_abs_error_deg': float(np.max(np.abs(error_deg))),
        'steady_max_abs_error_deg': steady_max,
        'rms_error_deg': float(np.sqrt(np.mean(error_deg[steady] ** 2))),
        'mu_s': steady_max / max_velocity if max_velocity > 0.0 else math.inf,
        'mu_thesis_s': steady_max / THESIS_VELOCITY_DEG_S,
        'max_velocity_deg_s': max_velocity,
        'valve_saturation_fraction': float(np.mean(saturated)),
    }
