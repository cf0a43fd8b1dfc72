"""Lock-step closed loop of plant, controller and reference, with a per-tick log.

Each period k: sample the sensors, evaluate the reference at t_k, compute the command,
hold it for dt while the plant integrates. No clock is read: ``t_k = k dt``.
"""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np

from hydraulic_plant_sim import HydraulicPlant, PlantParams
from trajectory_gen import Profile
from vdc_controller.pid import PidController
from vdc_controller.types import Reference
from vdc_controller.vdc import VdcController

LOG_FIELDS = ('t', 'theta_d', 'omega_d', 'theta', 'theta_true', 'omega_true', 'error',
              'u_d', 'u', 'p_a', 'p_b', 'p_s', 'theta_b1', 'theta_b2', 'theta_b3',
              'omega_est', 'saturated')

Controller = PidController | VdcController
Progress = Callable[[float], None]


def run(controller: Controller, plant_params: PlantParams, profile: Profile, duration: float,
        dt: float = 1e-3, progress: Progress | None = None, progress_every: float = 5.0
        ) -> dict[str, np.ndarray]:
    """Simulate ``duration`` seconds at control period ``dt``.

    The plant starts at rest, in static equilibrium at theta_d(0).

    Args:
        controller: a PID or VDC controller (fresh or reset).
        plant_params: plant parameters.
        profile: reference trajectory.
        duration: simulated time [s].
        dt: control period [s].
        progress: called with the fraction done every ``progress_every`` simulated seconds.
        progress_every: progress interval [s].
    """
    steps = int(round(duration / dt))
    plant = HydraulicPlant(plant_params, theta0=profile(0.0)[0], period=dt)
    log = {name: np.zeros(steps) for name in LOG_FIELDS}
    every = max(1, int(round(progress_every / dt)))
    is_vdc = isinstance(controller, VdcController)
    nan = math.nan
    for k in range(steps):
        t = k * dt
        sample = plant.measure()
        th_d, om_d, al_d = profile(t)
        out = controller.update(Reference(th_d, om_d, al_d), sample, dt)
        plant.step(out.u)
        log['t'][k] = t
        log['theta_d'][k] = th_d
        log['omega_d'][k] = om_d
        log['theta'][k] = sample.theta
        log['error'][k] = out.error
        log['u'][k] = out.u
        log['p_a'][k] = sample.p_a
        log['p_b'][k] = sample.p_b
        log['p_s'][k] = sample.p_s
        log['omega_est'][k] = out.omega
        log['saturated'][k] = 1.0 if out.saturated else 0.0
        log['theta_true'][k] = plant.x[4]
        log['omega_true'][k] = plant.x[5]
        if is_vdc:
            log['u_d'][k] = out.u_d
            tb = out.theta_b
            log['theta_b1'][k] = tb[0] if tb else nan
            log['theta_b2'][k] = tb[1] if tb else nan
            log['theta_b3'][k] = tb[2] if tb else nan
        else:
            log['u_d'][k] = out.u
            log['theta_b1'][k] = log['theta_b2'][k] = log['theta_b3'][k] = nan
        if progress is not None and (k + 1) % every == 0:
            progress((k + 1) / steps)
    return log
