"""Reference scenario for validating the fixed-step integrator against scipy's solve_ivp.

The scenario starts at rest at 12 deg (gravity zero, piston mid-gap) and applies a sampled
valve command u_k = 0.6 sin(2 pi 2 t_k) + 0.2 sin(2 pi 7 t_k) [V], held for each 1 ms
period. The shaft reverses several times, so the piston crosses the backlash gap and the
contact switches flanks: the hardest part for an integrator.
"""

from __future__ import annotations

import math

import numpy as np

from hydraulic_plant_sim import model
from hydraulic_plant_sim.model import Array
from hydraulic_plant_sim.params import PlantParams
from vdc_common.units import DEG

# Scale of each state for error norms: 1 bar, 1 deg, 1 deg/s, 1 V, 1 V/s.
STATE_SCALE = np.array([1e5, 1e5, DEG, DEG, DEG, DEG, 1.0, 1.0])


def command(t: float) -> float:
    """The scenario's valve command at sample time t [V]."""
    return 0.6 * math.sin(2.0 * math.pi * 2.0 * t) + 0.2 * math.sin(2.0 * math.pi * 7.0 * t)


def initial_state(params: PlantParams) -> Array:
    """Rest at 12 deg."""
    return model.static_equilibrium(12.0 * DEG, params)


def run_fixed_step(params: PlantParams, duration: float, dt: float = 1e-3,
                   max_substep: float | None = None) -> Array:
    """States at every sample, integrated with the RK4 kernel."""
    p = model.pack_params(params)
    x = initial_state(params)
    h = params.max_substep if max_substep is None else max_substep
    substeps = model.substeps_for(dt, h)
    n = int(round(duration / dt))
    out = np.empty((n + 1, model.N_STATE))
    out[0] = x
    for k in range(n):
        model.rk4_integrate(x, command(k * dt), p, dt, substeps)
        out[k + 1] = x
    return out


def run_solve_ivp(params: PlantParams, duration: float, dt: float = 1e-3,
                  method: str = 'Radau', rtol: float = 1e-10, atol_scale: float = 1e-10
                  ) -> Array:
    """States at every sample from solve_ivp, restarted at each sample (u is held)."""
    from scipy.integrate import solve_ivp

    p = model.pack_params(params)
    x = initial_state(params)
    atol = STATE_SCALE * atol_scale
    n = int(round(duration / dt))
    out = np.empty((n + 1, model.N_STATE))
    out[0] = x
    for k in range(n):
        u = command(k * dt)
        sol = solve_ivp(model.f, (0.0, dt), x, method=method, rtol=rtol, atol=atol,
                        args=(u, p))
        if not sol.success:
            raise RuntimeError(f'solve_ivp failed at sample {k}: {sol.message}')
        x = sol.y[:, -1]
        out[k + 1] = x
    return out


def scaled_max_error(a: Array, b: Array) -> Array:
    """Max over time of |a - b| per state, in units of ``STATE_SCALE``."""
    error: Array = np.max(np.abs(a - b), axis=0) / STATE_SCALE
    return error
