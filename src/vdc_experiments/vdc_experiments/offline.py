"""The thesis experiment offline: every controller on the thesis sine, no ROS needed.

Usage::

    python -m vdc_experiments.offline --duration 120 --out results/offline
    make offline DURATION=120 OUT=results/offline

Writes ``<out>/summary.json``, ``<out>/results.md``, one ``<out>/<run>.npz`` log and one
``<out>/fig_<run>.png`` per run, and ``<out>/fig_error_comparison.png``. Runs are spread
over two worker processes (the machines have two cores); each reports its progress.
"""

from __future__ import annotations

import argparse
import json
import math
import multiprocessing
import sys
import time
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from vdc_controller.presets import make_controller
from vdc_experiments import closed_loop, config
from vdc_experiments.metrics import tracking_metrics

# The four controllers the issue and the controller node's ``law`` parameter name.
MAIN_RUNS = ('pid', 'vdc', 'vdc_bsi', 'vdc_adaptive')
# The thesis max|e| measured on the rig (4.4), for the comparison.
THESIS_MAX_ERROR_DEG = {'pid': 5.3319, 'vdc': 1.7732, 'vdc_bsi': 0.2761}
SUMMARY_KEYS = ('max_abs_error_deg', 'steady_max_abs_error_deg', 'rms_error_deg', 'mu_s',
                'mu_thesis_s', 'valve_saturation_fraction', 'theta_b_final')


@dataclass(frozen=True)
class RunSpec:
    """One run: a name, the law and parameter overrides on top of controller.yaml."""

    name: str
    law: str
    overrides: dict[str, Any] = field(default_factory=dict)
    description: str = ''


RUNS = (
    RunSpec('pid', 'pid', description='PID, Table 4.1 gains'),
    RunSpec('vdc', 'vdc', description='VDC, Table 4.1 gains, gravity in the model'),
    RunSpec('vdc_bsi', 'vdc_bsi', description='VDC + adaptive backlash inverse (motion)'),
    RunSpec('vdc_adaptive', 'vdc_adaptive',
            description='VDC + backlash inverse + P-function parameter adaptation'),
    RunSpec('vdc_bsi_valve', 'vdc_bsi', {'bsi_placement': 'valve'},
            description='VDC + adaptive backlash inverse on the valve signal (thesis App. D)'),
    RunSpec('vdc_eq3_20', 'vdc',
            {'model.gravity_moment': 0.0, 'model.coulomb': 0.0, 'model.viscous': 0.0},
            description='VDC with (3.20) as printed: J w_r_dot only, no gravity/friction'),
)


def _progress_printer(name: str, duration: float) -> Any:
    start = time.monotonic()

    def report(fraction: float) -> None:
        elapsed = time.monotonic() - start
        print(f'  [{name:>13s}] {100.0 * fraction:5.1f} %  {fraction * duration:6.1f} s '
              f'simulated  {elapsed:5.1f} s wall', file=sys.stderr, flush=True)

    return report


def run_one(spec: RunSpec, duration: float, dt: float, out: Path | None,
            quiet: bool = False, plant_overrides: dict[str, Any] | None = None
            ) -> tuple[str, dict[str, Any], dict[str, np.ndarray], float]:
    """Simulate one run; return its name, summary entry, log and wall time [s]."""
    flat = config.controller_parameters()
    flat.update(spec.overrides)
    controller = make_controller(spec.law, flat, dt)
    plant = config.plant_params()
    if plant_overrides:
        plant = plant.replace(**plant_overrides)
    profile = config.reference_profile()
    progress = None if quiet else _progress_printer(spec.name, duration)
    start = time.perf_counter()
    log = closed_loop.run(controller, plant, profile, duration, dt, progress,
                          progress_every=max(duration / 4.0, dt))
    wall = time.perf_counter() - start
    summary = summarize(log, spec)
    if out is not None:
        np.savez_compressed(out / f'{spec.name}.npz', **log)
    return spec.name, summary, log, wall


def summarize(log: dict[str, np.ndarray], spec: RunSpec | None = None,
              steady_window: float = 20.0) -> dict[str, Any]:
    """Summary entry of one run (``SUMMARY_KEYS`` plus a description)."""
    metrics = tracking_metrics(log['t'], log['theta_d'], log['theta'],
                               log['saturated'], steady_window=steady_window)
    theta_b = None
    if not math.isnan(float(log['theta_b1'][-1])):
        theta_b = [float(log[f'theta_b{i}'][-1]) for i in (1, 2, 3)]
    entry: dict[str, Any] = {key: metrics[key] for key in SUMMARY_KEYS[:-1]}
    entry['theta_b_final'] = theta_b
    entry['max_velocity_deg_s'] = metrics['max_velocity_deg_s']
    if spec is not None:
        entry['law'] = spec.law
        entry['description'] = spec.description
    return entry


def format_table(summary: dict[str, dict[str, Any]]) -> str:
    """Markdown table of the comparison, one row per run."""
    header = ('| run | max\\|e\\| [deg] | max\\|e\\| last 20 s [deg] | RMS last 20 s [deg] '
              '| mu, measured max velocity [s] | mu, thesis /57.2958 [s] | valve saturated '
              '| theta_b final |')
    rule = '|' + '---|' * 8
    rows = [header, rule]
    for name, s in summary.items():
        tb = s['theta_b_final']
        tb_text = '-' if tb is None else '(' + ', '.join(f'{v:.4g}' for v in tb) + ')'
        rows.append(
            f"| {name} | {s['max_abs_error_deg']:.3f} | {s['steady_max_abs_error_deg']:.3f} "
            f"| {s['rms_error_deg']:.3f} | {s['mu_s']:.4f} | {s['mu_thesis_s']:.4f} "
            f"| {100.0 * s['valve_saturation_fraction']:.2f} % | {tb_text} |")
    return '\n'.join(rows)


def thesis_comparison(summary: dict[str, dict[str, Any]]) -> str:
    """Markdown table: simulated steady max|e| against the rig's, and their ratios."""
    rows = ['| controller | rig max\\|e\\| [deg] (thesis 4.4) | simulated steady max\\|e\\| '
            '[deg] |', '|---|---|---|']
    for name, rig in THESIS_MAX_ERROR_DEG.items():
        if name in summary:
            simulated = summary[name]['steady_max_abs_error_deg']
            rows.append(f'| {name} | {rig:.3f} | {simulated:.3f} |')
    sim = {k: summary[k]['steady_max_abs_error_deg'] for k in THESIS_MAX_ERROR_DEG
           if k in summary}
    if len(sim) == 3:
        rig = THESIS_MAX_ERROR_DEG
        rows.append('')
        rows.append(f"Ratios PID/VDC: rig {rig['pid'] / rig['vdc']:.2f}, simulated "
                    f"{sim['pid'] / sim['vdc']:.2f}. VDC/VDC+BSI: rig "
                    f"{rig['vdc'] / rig['vdc_bsi']:.2f}, simulated "
                    f"{sim['vdc'] / sim['vdc_bsi']:.2f}.")
    return '\n'.join(rows)


def run_experiment(duration: float, out: Path, dt: float = 1e-3,
                   runs: Sequence[RunSpec] = RUNS, workers: int = 2, plots: bool = True,
                   quiet: bool = False, plant_overrides: dict[str, Any] | None = None
                   ) -> dict[str, dict[str, Any]]:
    """Run ``runs`` for ``duration`` s each; write summary, table, logs and figures.

    ``plant_overrides`` changes plant parameters (by ``PlantParams`` field name) for a
    sensitivity study; the controllers keep their configured models.
    """
    out.mkdir(parents=True, exist_ok=True)
    start = time.perf_counter()
    jobs = [(spec, duration, dt, out, quiet, plant_overrides) for spec in runs]
    if workers > 1:
        with multiprocessing.get_context('fork').Pool(workers) as pool:
            results = pool.starmap(run_one, jobs)
    else:
        results = [run_one(*job) for job in jobs]
    wall = time.perf_counter() - start
    summary = {name: entry for name, entry, _, _ in results}
    logs = {name: log for name, _, log, _ in results}
    (out / 'summary.json').write_text(json.dumps(summary, indent=2) + '\n')
    table = format_table(summary)
    comparison = thesis_comparison(summary)
    simulated = duration * len(runs)
    timing = (f'{len(runs)} runs x {duration:g} s = {simulated:g} s simulated in {wall:.1f} s '
              f'wall: {simulated / wall:.1f}x real time ({workers} worker processes).')
    (out / 'results.md').write_text(f'{table}\n\n{comparison}\n\n{timing}\n')
    if plots:
        from vdc_experiments import plots as plotting

        for name, log in logs.items():
            plotting.run_figure(name, log, out / f'fig_{name}.png')
        plotting.comparison_figure({k: logs[k] for k in MAIN_RUNS if k in logs},
                                   out / 'fig_error_comparison.png')
    if not quiet:
        print(table)
        print()
        print(comparison)
        print()
        print(timing)
        print(f'wrote {out}/summary.json, results.md, *.npz and fig_*.png')
    return summary


def _parse_value(text: str) -> bool | int | float | str:
    """'true'/'false', an integer or a float; anything else stays a string."""
    lowered = text.strip().lower()
    if lowered in ('true', 'false'):
        return lowered == 'true'
    for kind in (int, float):
        try:
            return kind(text)
        except ValueError:
            pass
    return text


def main(argv: Sequence[str] | None = None) -> int:
    """Command-line entry point."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--duration', type=float, default=120.0,
                        help='simulated seconds per controller (thesis: 120)')
    parser.add_argument('--out', type=Path, default=Path('results/offline'),
                        help='output directory')
    parser.add_argument('--dt', type=float, default=1e-3, help='control period [s]')
    parser.add_argument('--workers', type=int, default=2, help='worker processes')
    parser.add_argument('--no-plots', action='store_true', help='skip the figures')
    parser.add_argument('--only', default='', help='comma-separated run names (default: all)')
    parser.add_argument('--set-plant', action='append', default=[], metavar='NAME=VALUE',
                        help='override a plant parameter (repeatable), e.g. '
                        'supply_pressure=5e6')
    args = parser.parse_args(argv)
    overrides: dict[str, Any] = {}
    for item in args.set_plant:
        name, sep, value = item.partition('=')
        if not sep:
            parser.error(f'--set-plant {item!r}: expected NAME=VALUE')
        overrides[name] = _parse_value(value)
    runs = RUNS
    if args.only:
        wanted = args.only.split(',')
        unknown = sorted(set(wanted) - {spec.name for spec in RUNS})
        if unknown:
            parser.error(f'--only: unknown runs {unknown}; known: {[s.name for s in RUNS]}')
        runs = tuple(spec for spec in RUNS if spec.name in wanted)
    if not (args.duration > 0.0 and math.isfinite(args.duration)):
        parser.error('--duration must be a positive number of seconds')
    if not 0.0 < args.dt <= 0.01:
        parser.error('--dt must lie in (0, 0.01] s')
    try:
        from hydraulic_plant_sim import PlantParams

        PlantParams.from_mapping(overrides)
    except ValueError as exc:
        parser.error(f'--set-plant: {exc}')
    run_experiment(args.duration, args.out, args.dt, runs=runs, workers=max(1, args.workers),
                   plots=not args.no_plots, plant_overrides=overrides or None)
    return 0


if __name__ == '__main__':
    sys.exit(main())
