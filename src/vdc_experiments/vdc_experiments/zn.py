"""Ziegler-Nichols ultimate-gain experiment on the plant model, as the thesis did on the rig.

A P-only loop (k_I = k_D = 0) holds the arm at the thesis sine's bias and receives a small
reference step; the gain is bisected (geometrically) until the oscillation neither grows
nor decays. Then (4.6)-(4.8) give the PID gains.

Usage::

    python -m vdc_experiments.zn
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence

from hydraulic_plant_sim import HydraulicPlant, PlantParams
from trajectory_gen import Step
from vdc_common.runlog import Array
from vdc_common.units import DEG
from vdc_controller.pid import PidController, PidGains, ZieglerNicholsResult, find_critical_gain
from vdc_experiments import closed_loop, config


def p_only_experiment(params: PlantParams, kp: float, duration: float = 6.0,
                      settle: float = 1.0, step: float = 0.5 * DEG, dt: float = 1e-3
                      ) -> tuple[Array, Array]:
    """Closed loop with u = k_P e after a ``step`` [rad] at t = 0.2 s.

    The plant starts at rest at the bias.

    Returns:
        Time [s] and true shaft angle [rad] after ``settle`` seconds (the oscillation).
    """
    bias = 12.0 * DEG
    profile = Step(initial=bias, final=bias + step, t_step=0.2).validate()
    law = PidController(PidGains(kp=kp, ki=0.0, kd=0.0), dt)
    plant = HydraulicPlant(params, theta0=profile(0.0)[0], period=dt)
    log = closed_loop.run(law, plant, profile, duration)
    keep = log.t >= settle
    return log.t[keep], log.theta_true[keep]


def tune(params: PlantParams | None = None, k_low: float = 5.0, k_high: float = 2000.0,
         iterations: int = 12) -> ZieglerNicholsResult:
    """Find k_c and T_c on the model and return the Z-N result."""
    plant = config.plant_params() if params is None else params
    return find_critical_gain(lambda kp: p_only_experiment(plant, kp), k_low, k_high,
                              iterations)


def main(argv: Sequence[str] | None = None) -> int:
    """Print k_c, T_c and the resulting gains next to Table 4.1's."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.parse_args(argv)
    result = tune()
    g = result.gains
    print(f'critical gain k_c = {result.k_c:.4g} V/rad ({result.k_c * DEG:.4g} V/deg), '
          f'period T_c = {result.t_c:.4g} s')
    print(f'Z-N PID (4.6)-(4.8): k_P = {g.kp * DEG:.4g} V/deg, k_I = {g.ki * DEG:.4g} '
          f'V/(deg s), k_D = {g.kd * DEG:.4g} V s/deg')
    print('Table 4.1:           k_P = 0.1 V/deg, k_I = 0.005 V/(deg s), k_D = 0.001 V s/deg')
    return 0


if __name__ == '__main__':
    sys.exit(main())
