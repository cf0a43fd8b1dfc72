"""The valve's flow function (3.51) and its inverse (3.61), guarded by (3.65)-(3.66).

Derivation (consistent signs). With f_p = A_A p_A - A_B p_B the pressure force in the
direction of positive rotation (the thesis's (3.49) with the sign flipped, because a
positive voltage turns our shaft positively) and chamber lengths L_A = V_A / A_A,
L_B = V_B / A_B, (3.41) on each chamber gives::

    (1/beta) df_p/dt = u_f - (A_A / L_A + A_B / L_B) y_dot                   (3.50)
    u_f = Q_A / L_A - Q_B / L_B                                            (3.51)
        = Y_v(s) theta_v,   theta_v = [c_p1, c_n1, c_p2, c_n2]                (3.54)
    Y_v(s) = [V(p_s-p_A)/L_A s+,  V(p_A-p_r)/L_A s-,
              V(p_s-p_B)/L_B s-,  V(p_B-p_r)/L_B s+]                         (3.53)

where y_dot = r w is the piston speed. (3.51) prints Q_A/x - Q_A/(l_0-x): the second flow
is Q_B. Row 3 of (3.53) prints V(p_a-p_r)/x: it is V(p_s-p_b)/x. The thesis has no dead
volumes, so its L_A = l_0 - x and L_B = x; with them the lengths never reach zero.

u_f is g+(p) s for s >= 0 and g-(p) s for s < 0 with::

    g+ = c_p1 V(p_s-p_A)/L_A + c_n2 V(p_B-p_r)/L_B                          (3.56)
    g- = c_n1 V(p_A-p_r)/L_A + c_p2 V(p_s-p_B)/L_B                          (3.57)

so when g+ > 0 and g- > 0, (3.65)-(3.66), u_f is strictly increasing in s and the inverse
is s = u_fd / g+ for u_fd >= 0 and s = u_fd / g- for u_fd < 0 (3.61). Because both branches
keep the sign of u_fd, the branch can be chosen from u_fd itself (the thesis's (3.61) picks
it with eps(-u_fd); in its sign convention u_f < 0 means s > 0).

When a condition fails (for example p_A >= p_s and p_B <= p_r while u_fd > 0: no flow can
be produced) ``invert`` damps the inverse to the closed valve and flags the result, so the
command stays bounded and never has the wrong sign.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import ClassVar

from vdc_common.ranges import NON_NEGATIVE, POSITIVE, Range, check_fields
from vdc_controller.errors import ControllerError


def signed_sqrt(dp: float, dp_laminar: float) -> float:
    """V(dp) of (3.44) with a laminar region: dp / (dp^2 + dp_l^2)^(1/4) [sqrt(Pa)].

    ``dp_laminar = 0`` gives the thesis's sqrt(|dp|) sign(dp) exactly.
    """
    if dp_laminar == 0.0:
        return math.copysign(math.sqrt(abs(dp)), dp) if dp != 0.0 else 0.0
    return dp / math.sqrt(math.sqrt(dp * dp + dp_laminar * dp_laminar))


@dataclass(frozen=True)
class ValveModel:
    """The controller's model of valve and chambers (theta_v and geometry).

    Attributes:
        c_p1, c_n1, c_p2, c_n2: flow coefficient estimates [m^3/(s V sqrt(Pa))], Table B.2.
        tank_pressure: p_r [Pa] (the thesis assumes 0 bar).
        laminar_pressure: laminar transition of V [Pa].
        area_a, area_b: A_A, A_B [m^2], Table B.3.
        dead_volume_a, dead_volume_b: [m^3].
        transmission_ratio: r [m/rad].
        min_gain: g_min, below which the inverse is damped (``invert``) [m^2/(s V)].
        voltage_limit: valve input range [V].
        spool_bandwidth: natural frequency of the spool's second-order response [Hz].
        spool_damping: its damping ratio [-].
    """

    c_p1: float = 3.564e-8
    c_n1: float = 3.564e-8
    c_p2: float = 3.564e-8
    c_n2: float = 3.564e-8
    tank_pressure: float = 0.0
    laminar_pressure: float = 2.0e5
    area_a: float = 0.0113
    area_b: float = 0.0133
    dead_volume_a: float = 1.5e-4
    dead_volume_b: float = 1.5e-4
    transmission_ratio: float = 0.010535
    min_gain: float = 1.0e-3
    voltage_limit: float = 10.0
    spool_bandwidth: float = 100.0
    spool_damping: float = 0.7
    #: Valid range of each field (``validate`` and the node's descriptors).
    RANGES: ClassVar[dict[str, Range]] = {
        **dict.fromkeys(('c_p1', 'c_n1', 'c_p2', 'c_n2', 'area_a', 'area_b', 'dead_volume_a',
                         'dead_volume_b', 'transmission_ratio', 'min_gain', 'voltage_limit',
                         'spool_bandwidth', 'spool_damping'),
                        POSITIVE),
        'tank_pressure': NON_NEGATIVE, 'laminar_pressure': NON_NEGATIVE}

    def validate(self) -> ValveModel:
        """Raise ControllerError naming the first non-positive field."""
        check_fields(self, self.RANGES, '', ControllerError)
        return self

    def chamber_lengths(self, phi: float) -> tuple[float, float]:
        """Effective lengths L_A = V_A0/A_A + r phi, L_B = V_B0/A_B + r (2 pi - phi) [m]."""
        r = self.transmission_ratio
        length_a = self.dead_volume_a / self.area_a + r * phi
        length_b = self.dead_volume_b / self.area_b + r * (2.0 * math.pi - phi)
        floor_a = 0.1 * self.dead_volume_a / self.area_a
        floor_b = 0.1 * self.dead_volume_b / self.area_b
        return max(length_a, floor_a), max(length_b, floor_b)


def valve_regressor(s: float, p_a: float, p_b: float, p_s: float, lengths: tuple[float, float],
                    model: ValveModel) -> tuple[float, float, float, float]:
    """Y_v(s) of (3.53) in this package's sign convention [m^2/(s V) * V / (m^3/(s V sqrt Pa))].

    Returns:
        The four entries multiplying c_p1, c_n1, c_p2, c_n2.
    """
    length_a, length_b = lengths
    dpl = model.laminar_pressure
    p_r = model.tank_pressure
    if s >= 0.0:
        return (signed_sqrt(p_s - p_a, dpl) / length_a * s, 0.0, 0.0,
                signed_sqrt(p_b - p_r, dpl) / length_b * s)
    return (0.0, signed_sqrt(p_a - p_r, dpl) / length_a * s,
            signed_sqrt(p_s - p_b, dpl) / length_b * s, 0.0)


def flow_function(s: float, p_a: float, p_b: float, p_s: float, lengths: tuple[float, float],
                  model: ValveModel) -> float:
    """u_f = Y_v(s) theta_v of (3.51) [m^2/s]."""
    y = valve_regressor(s, p_a, p_b, p_s, lengths, model)
    return y[0] * model.c_p1 + y[1] * model.c_n1 + y[2] * model.c_p2 + y[3] * model.c_n2


def branch_gains(p_a: float, p_b: float, p_s: float, lengths: tuple[float, float],
                 model: ValveModel) -> tuple[float, float]:
    """(g+, g-) of (3.56)-(3.57) [m^2/(s V)]."""
    length_a, length_b = lengths
    dpl = model.laminar_pressure
    p_r = model.tank_pressure
    g_pos = (model.c_p1 * signed_sqrt(p_s - p_a, dpl) / length_a
             + model.c_n2 * signed_sqrt(p_b - p_r, dpl) / length_b)
    g_neg = (model.c_n1 * signed_sqrt(p_a - p_r, dpl) / length_a
             + model.c_p2 * signed_sqrt(p_s - p_b, dpl) / length_b)
    return g_pos, g_neg


def invert(u_fd: float, p_a: float, p_b: float, p_s: float, lengths: tuple[float, float],
           model: ValveModel) -> tuple[float, bool]:
    """Valve voltage s giving u_f = u_fd, (3.61), bounded where the valve cannot deliver.

    With g the gain of u_fd's branch (g+ for u_fd >= 0, g- otherwise) and g_min =
    ``model.min_gain``::

        s = u_fd / g                if g >= g_min     (3.61), exact
            u_fd g / g_min^2        if 0 < g < g_min  (damped)
            0                       if g <= 0

    Near and above the supply pressure (p_A -> p_s while decelerating, pressure
    intensification) g+ -> 0 and then < 0: opening the valve positively would push oil
    from A back into the supply, so no positive s raises u_f, and the best a positive
    demand can get is the closed valve. (3.61) as printed divides by the vanishing g and
    drives the valve to its limit with the wrong effect. The middle branch is the
    minimiser of (g s - u_fd)^2 + (g_min^2 - g^2) s^2, a damped least-squares inverse
    whose damping vanishes at g = g_min, so s is continuous in g, keeps u_fd's sign (or
    is 0) and |s| <= |u_fd| / g_min everywhere.

    Returns:
        ``(s, feasible)``: ``feasible`` is False when the branch's condition (3.65) or
        (3.66), g >= g_min, failed.
    """
    g_pos, g_neg = branch_gains(p_a, p_b, p_s, lengths, model)
    gain = g_pos if u_fd >= 0.0 else g_neg
    g_min = model.min_gain
    if gain >= g_min:
        return u_fd / gain, True
    if gain > 0.0:
        return u_fd * gain / (g_min * g_min), False
    return 0.0, False
