"""Right-hand side f(t, x, u, params) of the rig and its fixed-step integrator.

State ``x`` (indices ``S_*``):

====  ============  ========================================================
 0    p_A [Pa]      chamber A pressure (gauge)
 1    p_B [Pa]      chamber B pressure (gauge)
 2    phi [rad]     piston equivalent angle (chamber A length is r phi)
 3    w_p [rad/s]   piston equivalent angular velocity
 4    theta [rad]   shaft angle (what the encoder sees)
 5    w [rad/s]     shaft angular velocity
 6    s [V]         spool position in volts (only with spool dynamics)
 7    s_dot [V/s]   spool velocity (only with spool dynamics)
====  ============  ========================================================

Equations (thesis numbers; the derivations fix the slips noted inline):

* Valve, (3.45)-(3.46), with the second coefficient of (3.46) read as c_p2 (the thesis
  prints c_n1 twice)::

      Q_A = c_p1 V(p_s - p_A) s+  + c_n1 V(p_A - p_r) s-
      Q_B = -c_n2 V(p_B - p_r) s+ - c_p2 V(p_s - p_B) s-

  with s+ = max(s, 0), s- = min(s, 0) and V(dp) = dp / (dp^2 + dp_l^2)^(1/4), the signed
  square root (3.44) made laminar (linear) for |dp| << dp_l so it has no singularity.
* Chambers, (3.41) applied to each side. With V_A = V_A0 + A_A r phi and
  V_B = V_B0 + A_B r (2 pi - phi)::

      dp_A/dt = beta_A / V_A (Q_A - A_A r w_p - Q_leak - Q_relief,A)
      dp_B/dt = beta_B / V_B (Q_B + A_B r w_p + Q_leak - Q_relief,B)

  (3.47)-(3.48) print +A_B x_dot in both; chamber B's volume grows when A's shrinks, so
  the piston term has opposite signs. beta falls linearly below ``air_release_pressure``
  (absolute), so the absolute pressure can approach but never cross zero.
* Transmission: the piston drives the shaft through a dead-zone contact (the physical
  backlash, 2.32-2.36 with m = 1)::

      z = phi - theta,  delta = z - c_r (z > c_r), z - c_l (z < c_l), 0 otherwise
      tau_c = k_c delta + d_c (w_p - w), never pulling (sign of delta)

* Bodies::

      J_p dw_p/dt = r (A_A p_A - A_B p_B) - tau_c - b_p w_p
      J   dw/dt   = tau_c - m g l sin(theta - theta_hang) - tau_f(w)
      tau_f(w)    = (T_C + (T_S - T_C) exp(-(w/w_s)^2)) tanh(w/w_eps) + b w

  The pressure torque r (A_A p_A - A_B p_B) is -r f_p with the thesis's f_p of (3.49):
  we orient the shaft so that a positive valve voltage turns it positively.
* Spool (optional): s'' = w_v^2 (sat(u) - s) - 2 zeta w_v s'.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import numpy as np
import numpy.typing as npt

from hydraulic_plant_sim._jit import jit

if TYPE_CHECKING:  # pragma: no cover
    from hydraulic_plant_sim.params import PlantParams

S_PA, S_PB, S_PHI, S_WP, S_TH, S_W, S_SP, S_SV = range(8)
N_STATE = 8

(P_PS, P_PR, P_PATM, P_CP1, P_CN1, P_CP2, P_CN2, P_UMAX, P_DPL, P_SPOOL, P_WV, P_ZV,
 P_BETA, P_AA, P_AB, P_VA0, P_VB0, P_PAIR, P_PREL, P_KREL, P_KLEAK, P_R, P_JP, P_BP,
 P_CR, P_CL, P_KC, P_DC, P_J, P_MGL, P_THH, P_TC, P_TS, P_WS, P_B, P_WE) = range(36)
N_PARAM = 36

TWO_PI = 2.0 * math.pi

# A float64 vector: the state x, its derivative dx, the packed parameters p.
Array = npt.NDArray[np.float64]


def pack_params(params: PlantParams) -> Array:
    """Flatten ``PlantParams`` into the float64 vector the kernels index with ``P_*``."""
    p = np.zeros(N_PARAM)
    p[P_PS] = params.supply_pressure
    p[P_PR] = params.tank_pressure
    p[P_PATM] = params.atmospheric_pressure
    p[P_CP1] = params.c_p1
    p[P_CN1] = params.c_n1
    p[P_CP2] = params.c_p2
    p[P_CN2] = params.c_n2
    p[P_UMAX] = params.valve_voltage_limit
    p[P_DPL] = params.laminar_pressure
    p[P_SPOOL] = 1.0 if params.spool_dynamics else 0.0
    p[P_WV] = params.spool_natural_frequency
    p[P_ZV] = params.spool_damping
    p[P_BETA] = params.bulk_modulus
    p[P_AA] = params.area_a
    p[P_AB] = params.area_b
    p[P_VA0] = params.dead_volume_a
    p[P_VB0] = params.dead_volume_b
    p[P_PAIR] = params.air_release_pressure
    p[P_PREL] = params.relief_pressure
    p[P_KREL] = params.relief_gain
    p[P_KLEAK] = params.leakage_coefficient
    p[P_R] = params.transmission_ratio
    p[P_JP] = params.piston_inertia
    p[P_BP] = params.piston_viscous
    p[P_CR] = params.backlash_right
    p[P_CL] = params.backlash_left
    p[P_KC] = params.contact_stiffness
    p[P_DC] = params.contact_damping
    p[P_J] = params.load_inertia
    p[P_MGL] = params.gravity_torque_amplitude
    p[P_THH] = params.hanging_angle
    p[P_TC] = params.coulomb_torque
    p[P_TS] = params.static_torque
    p[P_WS] = params.stribeck_velocity
    p[P_B] = params.viscous_friction
    p[P_WE] = params.friction_smoothing_velocity
    return p


@jit
def signed_sqrt(dp: float, dp_laminar: float) -> float:
    """V(dp) of (3.44), smoothed: dp / (dp^2 + dp_l^2)^(1/4) [sqrt(Pa)]."""
    return dp / math.sqrt(math.sqrt(dp * dp + dp_laminar * dp_laminar))


@jit
def valve_flows(s: float, p_a: float, p_b: float, p: Array) -> tuple[float, float]:
    """Flows into chambers A and B, (3.45)-(3.46) [m^3/s] for spool signal ``s`` [V]."""
    ps = p[P_PS]
    pr = p[P_PR]
    dpl = p[P_DPL]
    if s >= 0.0:
        q_a = p[P_CP1] * signed_sqrt(ps - p_a, dpl) * s
        q_b = -p[P_CN2] * signed_sqrt(p_b - pr, dpl) * s
    else:
        q_a = p[P_CN1] * signed_sqrt(p_a - pr, dpl) * s
        q_b = -p[P_CP2] * signed_sqrt(ps - p_b, dpl) * s
    return q_a, q_b


@jit
def contact_torque(phi: float, theta: float, w_p: float, w: float, p: Array) -> float:
    """Torque the piston applies to the shaft through the backlash [N m]."""
    z = phi - theta
    if z > p[P_CR]:
        tau = p[P_KC] * (z - p[P_CR]) + p[P_DC] * (w_p - w)
        return tau if tau > 0.0 else 0.0
    if z < p[P_CL]:
        tau = p[P_KC] * (z - p[P_CL]) + p[P_DC] * (w_p - w)
        return tau if tau < 0.0 else 0.0
    return 0.0


@jit
def friction_torque(w: float, p: Array) -> float:
    """Coulomb + Stribeck + viscous friction on the shaft side [N m]."""
    ratio = w / p[P_WS]
    level = p[P_TC] + (p[P_TS] - p[P_TC]) * math.exp(-ratio * ratio)
    torque: float = level * math.tanh(w / p[P_WE]) + p[P_B] * w
    return torque


@jit
def effective_bulk_modulus(pressure: float, p: Array) -> float:
    """beta, reduced linearly below the air-release pressure (absolute) [Pa]."""
    absolute = pressure + p[P_PATM]
    beta: float = p[P_BETA]
    if absolute >= p[P_PAIR]:
        return beta
    if absolute <= 0.0:
        return 0.0
    reduced: float = p[P_BETA] * absolute / p[P_PAIR]
    return reduced


@jit
def rhs(x: Array, u: float, p: Array, dx: Array) -> None:
    """Write dx/dt = f(x, u) into ``dx`` (time-invariant; ``u`` is the valve command [V])."""
    p_a = x[S_PA]
    p_b = x[S_PB]
    phi = x[S_PHI]
    w_p = x[S_WP]
    theta = x[S_TH]
    w = x[S_W]
    umax = p[P_UMAX]
    command = u if u < umax else umax
    command = command if command > -umax else -umax
    if p[P_SPOOL] > 0.5:
        s = x[S_SP]
        s = s if s < umax else umax
        s = s if s > -umax else -umax
        wv = p[P_WV]
        dx[S_SP] = x[S_SV]
        dx[S_SV] = wv * wv * (command - x[S_SP]) - 2.0 * p[P_ZV] * wv * x[S_SV]
    else:
        s = command
        dx[S_SP] = 0.0
        dx[S_SV] = 0.0
    q_a, q_b = valve_flows(s, p_a, p_b, p)
    r = p[P_R]
    area_a = p[P_AA]
    area_b = p[P_AB]
    vol_a = p[P_VA0] + area_a * r * phi
    vol_b = p[P_VB0] + area_b * r * (TWO_PI - phi)
    vol_a = vol_a if vol_a > 0.1 * p[P_VA0] else 0.1 * p[P_VA0]
    vol_b = vol_b if vol_b > 0.1 * p[P_VB0] else 0.1 * p[P_VB0]
    q_leak = p[P_KLEAK] * (p_a - p_b)
    relief_a = p_a - p[P_PREL]
    relief_b = p_b - p[P_PREL]
    q_rel_a = p[P_KREL] * relief_a if relief_a > 0.0 else 0.0
    q_rel_b = p[P_KREL] * relief_b if relief_b > 0.0 else 0.0
    dx[S_PA] = effective_bulk_modulus(p_a, p) / vol_a * (
        q_a - area_a * r * w_p - q_leak - q_rel_a)
    dx[S_PB] = effective_bulk_modulus(p_b, p) / vol_b * (
        q_b + area_b * r * w_p + q_leak - q_rel_b)
    tau_c = contact_torque(phi, theta, w_p, w, p)
    tau_p = r * (area_a * p_a - area_b * p_b)
    dx[S_PHI] = w_p
    dx[S_WP] = (tau_p - tau_c - p[P_BP] * w_p) / p[P_JP]
    dx[S_TH] = w
    tau_g = p[P_MGL] * math.sin(theta - p[P_THH])
    dx[S_W] = (tau_c - tau_g - friction_torque(w, p)) / p[P_J]


@jit
def rk4_integrate(x: Array, u: float, p: Array, dt: float, substeps: int) -> None:
    """Advance ``x`` in place by ``dt`` with ``substeps`` classical RK4 steps, u held."""
    h = dt / substeps
    n = x.shape[0]
    k1 = np.empty(n)
    k2 = np.empty(n)
    k3 = np.empty(n)
    k4 = np.empty(n)
    tmp = np.empty(n)
    for _ in range(substeps):
        rhs(x, u, p, k1)
        for i in range(n):
            tmp[i] = x[i] + 0.5 * h * k1[i]
        rhs(tmp, u, p, k2)
        for i in range(n):
            tmp[i] = x[i] + 0.5 * h * k2[i]
        rhs(tmp, u, p, k3)
        for i in range(n):
            tmp[i] = x[i] + h * k3[i]
        rhs(tmp, u, p, k4)
        for i in range(n):
            x[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i])


def f(t: float, x: Array, u: float, params: Array) -> Array:
    """dx/dt as a new array, the signature ``scipy.integrate.solve_ivp`` expects.

    Args:
        t: time [s] (unused: the plant is time-invariant; kept for the standard signature).
        x: state, see the module docstring.
        u: valve command [V], held over the call.
        params: ``pack_params(PlantParams)``.
    """
    del t
    dx = np.empty(N_STATE)
    rhs(np.asarray(x, dtype=float), float(u), params, dx)
    return dx


def substeps_for(dt: float, max_substep: float) -> int:
    """Number of RK4 sub-steps so that each is at most ``max_substep`` [s]."""
    return max(1, int(math.ceil(dt / max_substep - 1e-9)))


def static_equilibrium(theta: float, params: PlantParams) -> Array:
    """State at rest at shaft angle ``theta`` [rad] with the valve at null.

    The pressures satisfy the torque balance r (A_A p_A - A_B p_B) = m g l sin(theta - th_h)
    and the quiescent point of a critically lapped valve, A_B^2 (p_s - p_A) = A_A^2 p_B
    (equal piston speed per volt in both chambers). The piston rests on the flank the load
    pushes it against, deflected by tau / k_c.
    """
    r = params.transmission_ratio
    a_a = params.area_a
    a_b = params.area_b
    tau_g = params.gravity_torque_amplitude * math.sin(theta - params.hanging_angle)
    # [a_a, -a_b] [p_a, p_b]^T = tau_g / r ;  [a_b^2, a_a^2] [p_a, p_b]^T = a_b^2 p_s
    matrix = np.array([[a_a, -a_b], [a_b * a_b, a_a * a_a]])
    rhs_vec = np.array([tau_g / r, a_b * a_b * params.supply_pressure])
    p_a, p_b = np.linalg.solve(matrix, rhs_vec)
    if tau_g >= 0.0:
        phi = theta + params.backlash_right + tau_g / params.contact_stiffness
    else:
        phi = theta + params.backlash_left + tau_g / params.contact_stiffness
    x = np.zeros(N_STATE)
    x[S_PA] = p_a
    x[S_PB] = p_b
    x[S_PHI] = phi
    x[S_TH] = theta
    return x
