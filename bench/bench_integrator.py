"""Fixed-step RK4 kernel against scipy's solve_ivp at equal accuracy, same run.

Reference: Radau with rtol = 1e-10 on the integrator check scenario
(hydraulic_plant_sim.integrator_scenario, 0.3 s of a sampled two-tone valve command with
backlash crossings). The RK4 kernel's error on the shaft angle and velocity is measured;
then for Radau and LSODA the loosest rtol whose errors are no larger is found, and both are
timed on the same scenario.
"""

import os
import subprocess
import sys
import time
from collections.abc import Callable
from typing import Any

import numpy as np

from hydraulic_plant_sim import PlantParams, model
from hydraulic_plant_sim import integrator_scenario as scenario
from hydraulic_plant_sim._jit import JIT_ENABLED

DURATION = 0.3


def timed(fn: Callable[[], Any], repeat: int = 3) -> tuple[Any, float]:
    best = np.inf
    result = None
    for _ in range(repeat):
        start = time.perf_counter()
        result = fn()
        best = min(best, time.perf_counter() - start)
    return result, best


def main() -> int:
    params = PlantParams()
    scenario.run_fixed_step(params, 0.01)  # compile
    tight = scenario.run_solve_ivp(params, DURATION, method='Radau', rtol=1e-10,
                                   atol_scale=1e-10)
    fixed, t_fixed = timed(lambda: scenario.run_fixed_step(params, DURATION))
    err_fixed = scenario.scaled_max_error(fixed, tight)
    shaft = [model.S_TH, model.S_W]
    print(f'integrator check scenario: {DURATION:g} s, 1 ms samples; errors against Radau '
          'rtol 1e-10')
    print(f'RK4 kernel (numba={JIT_ENABLED}), h = {params.max_substep:g} s: '
          f'{t_fixed * 1e3:8.2f} ms  theta err {err_fixed[model.S_TH]:.2e} deg, '
          f'omega err {err_fixed[model.S_W]:.2e} deg/s, p_A err {err_fixed[0]:.2e} bar')
    if JIT_ENABLED:
        # The same kernels run as plain Python in a fresh process (numba disabled).
        code = ('import time; from hydraulic_plant_sim import PlantParams; '
                'from hydraulic_plant_sim import integrator_scenario as s; '
                f'p = PlantParams(); t = time.perf_counter(); s.run_fixed_step(p, {DURATION}); '
                'print(time.perf_counter() - t)')
        env = {**os.environ, 'HYDRAULIC_SIM_NO_JIT': '1'}
        out = subprocess.run([sys.executable, '-c', code], env=env, capture_output=True,
                             text=True, check=True)
        t_py = float(out.stdout.strip())
        print(f'RK4 kernel as plain Python (no numba):     {t_py * 1e3:8.2f} ms  '
              f'(numba speed-up {t_py / t_fixed:.0f}x)')
    for method in ('LSODA', 'Radau'):
        chosen = None
        for rtol in (1e-4, 1e-5, 1e-6, 1e-7, 1e-8, 1e-9):
            y = scenario.run_solve_ivp(params, DURATION, method=method, rtol=rtol, atol_scale=rtol)
            err = scenario.scaled_max_error(y, tight)
            if np.all(err[shaft] <= err_fixed[shaft]):
                chosen = (rtol, err)
                break
        if chosen is None:
            print(f'{method}: no rtol down to 1e-9 matched the RK4 accuracy')
            continue
        rtol, err = chosen
        _, t_ivp = timed(lambda m=method, r=rtol: scenario.run_solve_ivp(
            params, DURATION, method=m, rtol=r, atol_scale=r), repeat=1)
        print(f'solve_ivp {method:5s} rtol {rtol:.0e}:               {t_ivp * 1e3:8.2f} ms  '
              f'theta err {err[model.S_TH]:.2e} deg, omega err {err[model.S_W]:.2e} deg/s  '
              f'-> RK4 kernel is {t_ivp / t_fixed:.0f}x faster at equal accuracy')
    return 0


if __name__ == '__main__':
    sys.exit(main())
