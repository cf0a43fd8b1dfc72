"""Parameter projection: Zhu's P function (2.24) and the box projection of (2.73).

(2.24) defines an estimate P through its rate::

    dP/dt = rho s(t) kappa,   kappa = 0 if P <= x(t) and s <= 0,
                              kappa = 0 if P >= y(t) and s >= 0,
                              kappa = 1 otherwise,

with rho > 0 the update gain (the thesis reuses the symbol kappa for it) and x <= y the
bounds. Discretised with period dt we use the forward-Euler step of that rate followed by a
clip to [x, y], so a step that would cross a bound stops on it: the estimate can never leave
the bounds, which the continuous law guarantees and the plain Euler step would not.
"""

from __future__ import annotations

import math

from vdc_controller.errors import ControllerError


def projection_rate(value: float, s: float, rho: float, lower: float, upper: float) -> float:
    """dP/dt of (2.24) for the current estimate ``value`` and driving signal ``s``."""
    if value <= lower and s <= 0.0:
        return 0.0
    if value >= upper and s >= 0.0:
        return 0.0
    return rho * s


def projected_step(value: float, s: float, rho: float, lower: float, upper: float,
                   dt: float) -> float:
    """One discrete update: clip(value + dt * projection_rate(...), lower, upper).

    A NaN step (a NaN driving signal, or infinity times zero) leaves ``value`` unchanged, so
    the estimate stays inside the bounds under any input sequence.
    """
    new = value + dt * projection_rate(value, s, rho, lower, upper)
    if math.isnan(new):
        return value
    if new < lower:
        return lower
    if new > upper:
        return upper
    return new


def clip(value: float, lower: float, upper: float) -> float:
    """Box projection onto [lower, upper] (the f_b adjustment of (2.73) is clip - value)."""
    return lower if value < lower else upper if value > upper else value


def check_bounds(name: str, initial: float, lower: float, upper: float) -> None:
    """Raise ControllerError unless lower <= initial <= upper.

    Raises:
        ControllerError: naming ``name`` and the allowed range.
    """
    if not lower <= upper:
        raise ControllerError(f'{name}: lower bound {lower!r} exceeds upper bound {upper!r}')
    if not lower <= initial <= upper:
        raise ControllerError(
            f'{name} = {initial!r}: initial estimate outside its bounds [{lower}, {upper}]')
