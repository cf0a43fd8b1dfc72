"""Real-time factor of the offline thesis experiment: the registered laws x 120 s at 1 ms.

Goal: >= 50x real time on this 2-core machine. Prints the figure for two worker
processes (how ``make offline`` runs) and for one, measured side by side in this run.
"""

import sys
import time

from vdc_controller import registry
from vdc_experiments import offline

DURATION = 120.0
GOAL = 50.0


def measure(workers: int) -> float:
    runs = [spec for spec in offline.default_runs() if spec.name in registry.names()]
    start = time.perf_counter()
    offline_dir = offline.Path(f'/tmp/bench_offline_{workers}')
    offline.run_experiment(DURATION, offline_dir, runs=runs, workers=workers, plots=False,
                           quiet=True)
    wall = time.perf_counter() - start
    return len(runs) * DURATION / wall


def main() -> int:
    # Warm the numba cache so compile time is not measured.
    offline.run_experiment(0.1, offline.Path('/tmp/bench_offline_warm'), workers=1,
                           plots=False, quiet=True)
    rtf2 = measure(2)
    rtf1 = measure(1)
    print(f'offline experiment, {len(registry.names())} controllers x {DURATION:g} s, '
          'dt = 1 ms')
    print(f'  2 worker processes: {rtf2:6.1f}x real time  (goal {GOAL:g}x: '
          f'{"met" if rtf2 >= GOAL else "NOT met"}, ratio {rtf2 / GOAL:.2f})')
    print(f'  1 worker process:   {rtf1:6.1f}x real time  (2-process speed-up {rtf2 / rtf1:.2f})')
    return 0


if __name__ == '__main__':
    sys.exit(main())
