r"""The robustness matrix: every law on plants and references it was not tuned on.

Usage::

    python -m vdc_experiments.robustness --duration 60 --out results/robustness
    make robustness                      # the same, and the tables into docs/robustness.md

Runs the laws ``LAWS`` (the four registered laws, the thesis's valve placement and three
``vdc_bsi`` variants that show the gap identification) on every plant of ``PLANTS`` and
every reference of ``REFERENCES``, over two worker processes, and writes
``<out>/summary.json`` (one entry per cell: steady max |e| of the encoder's and of the true
angle, RMS, mean command step, saturation fraction, final estimates against the plant's
truth), ``<out>/results.md`` (the tables and the acceptance checks) and
``<out>/fig_convergence.png`` (the estimates against time). Any cell can be rerun alone with
the offline command that each entry's ``command`` gives (``cell_command``), e.g.::

    python -m vdc_experiments.offline --only vdc_bsi --duration 60 \\
        --set-plant load_mass=191.1 --profile multisine
"""

from __future__ import annotations

import argparse
import json
import math
import multiprocessing
import sys
import time
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from hydraulic_plant_sim import PlantParams
from hydraulic_plant_sim.params import ARCMIN
from vdc_common.units import RAD2DEG
from vdc_controller.identification import N_PARAMETERS
from vdc_controller.law import ControlLaw, LawOutput
from vdc_controller.types import Reference, Sample
from vdc_controller.vdc import ESTIMATE_NAMES
from vdc_experiments import closed_loop, config
from vdc_experiments.offline import ProfileSpec, make_profile, make_run
from vdc_experiments.report import summarize

NOMINAL = PlantParams()
_EDGES = ('c_p1', 'c_n1', 'c_p2', 'c_n2')

#: Plant cases: name -> ``PlantParams`` overrides. The controllers keep their models.
PLANTS: dict[str, dict[str, Any]] = {
    'nominal': {},
    'load +30 %': {'load_mass': 1.3 * NOMINAL.load_mass},
    'load -30 %': {'load_mass': 0.7 * NOMINAL.load_mass},
    'gap x0.5': {'backlash_right': 5.0 * ARCMIN, 'backlash_left': -5.0 * ARCMIN},
    'gap x2': {'backlash_right': 20.0 * ARCMIN, 'backlash_left': -20.0 * ARCMIN},
    'friction x2': {'coulomb_torque': 2.0 * NOMINAL.coulomb_torque,
                    'static_torque': 2.0 * NOMINAL.static_torque,
                    'viscous_friction': 2.0 * NOMINAL.viscous_friction},
    'supply 50 bar': {'supply_pressure': 50.0e5},
    'supply 160 bar': {'supply_pressure': 160.0e5},
    'beta 800 MPa': {'bulk_modulus': 8.0e8},
    'noise x3': {'angle_noise_std': 3.0 * NOMINAL.angle_noise_std,
                 'pressure_noise_std': 3.0 * NOMINAL.pressure_noise_std},
    'valve +30 %': {name: 1.3 * getattr(NOMINAL, name) for name in _EDGES},
    'valve -30 %': {name: 0.7 * getattr(NOMINAL, name) for name in _EDGES},
}

#: References: name -> profile (None: trajectory.yaml's, the thesis sine (4.9)).
REFERENCES: dict[str, ProfileSpec | None] = {
    'thesis sine': None,
    'sin(3t)': ProfileSpec('sine', {'frequency': 3.0}),
    'chirp': ProfileSpec('chirp'),
    'step': ProfileSpec('step'),
    'multi-sine': ProfileSpec('multisine'),
}


#: Held-out cases, fixed before the hydraulic identifier's noise level was chosen on the
#: matrix above (docs/derivations.md): other values of the same errors, and combinations.
HELD_OUT_PLANTS: dict[str, dict[str, Any]] = {
    'gap x1.5': {'backlash_right': 15.0 * ARCMIN, 'backlash_left': -15.0 * ARCMIN},
    'valve +15 %, beta 1000 MPa': {
        **{name: 1.15 * getattr(NOMINAL, name) for name in _EDGES}, 'bulk_modulus': 1.0e9},
    'load +15 %, friction x1.5': {
        'load_mass': 1.15 * NOMINAL.load_mass,
        'coulomb_torque': 1.5 * NOMINAL.coulomb_torque,
        'static_torque': 1.5 * NOMINAL.static_torque,
        'viscous_friction': 1.5 * NOMINAL.viscous_friction},
    'valve -20 %, supply 70 bar, gap x0.7': {
        **{name: 0.8 * getattr(NOMINAL, name) for name in _EDGES},
        'supply_pressure': 70.0e5, 'backlash_right': 7.0 * ARCMIN,
        'backlash_left': -7.0 * ARCMIN},
}
HELD_OUT_REFERENCES: dict[str, ProfileSpec | None] = {
    '6 deg sin(2t)': ProfileSpec('sine', {'frequency': 2.0, 'amplitude': math.radians(6.0)}),
    '3 deg chirp 0.2-1.5 Hz': ProfileSpec('chirp', {'amplitude': math.radians(3.0),
                                                    'f0': 0.2, 'f1': 1.5}),
    'thesis sine': None,
}
#: Every plant and reference a cell may name.
ALL_PLANTS = {**PLANTS, **HELD_OUT_PLANTS}
ALL_REFERENCES = {**REFERENCES, **HELD_OUT_REFERENCES}


@dataclass(frozen=True)
class LawCase:
    """A column of the matrix: a registered law and parameter overrides.

    Attributes:
        name: the column's name.
        law: registry name.
        overrides: controller parameters on top of controller.yaml.
        gap: the gap estimate's start: None (controller.yaml's), 'zero', 'double' or
            'exact' (the plant's true gap, adaptation off).
        references: the references it runs on (None: all).
    """

    name: str
    law: str
    overrides: dict[str, Any] = field(default_factory=dict)
    gap: str | None = None
    references: tuple[str, ...] | None = None


LAWS: tuple[LawCase, ...] = (
    LawCase('pid', 'pid'),
    LawCase('vdc', 'vdc'),
    LawCase('vdc_bsi', 'vdc_bsi'),
    LawCase('vdc_adaptive', 'vdc_adaptive'),
    LawCase('vdc_bsi_valve', 'vdc_bsi', {'bsi_placement': 'valve'}),
    LawCase('vdc_bsi exact gap', 'vdc_bsi', gap='exact', references=('thesis sine',)),
    LawCase('vdc_bsi gap from 0', 'vdc_bsi', gap='zero', references=('thesis sine',)),
    LawCase('vdc_bsi gap from 2x', 'vdc_bsi', gap='double', references=('thesis sine',)),
)
#: Decimation of the recorded estimate trajectories [ticks].
TRACE_EVERY = 100


def _arguments(option: str, values: Mapping[str, Any]) -> list[str]:
    return [f'{option} {name}={json.dumps(value)}' for name, value in values.items()]


def cell_command(case: LawCase, plant: str, reference: str, duration: float) -> str:
    """The offline command that reruns one cell alone."""
    params = config.plant_params().replace(**ALL_PLANTS[plant])
    run = 'vdc_bsi_valve' if case.name == 'vdc_bsi_valve' else case.law
    parts = ['python -m vdc_experiments.offline', f'--only {run}', f'--duration {duration:g}',
             '--no-plots']
    controller = {**(case.overrides if run != 'vdc_bsi_valve' else {}),
                  **gap_overrides(case, params)}
    parts += _arguments('--set-controller', controller)
    parts += _arguments('--set-plant', ALL_PLANTS[plant])
    spec = ALL_REFERENCES[reference]
    if spec is not None:
        parts.append(f'--profile {spec.kind}')
        parts += _arguments('--set-profile', spec.overrides)
    return ' '.join(parts)


def true_gap(params: PlantParams) -> tuple[float, float]:
    """The plant's (c_r, c_l) [deg]."""
    return (params.backlash_right * RAD2DEG, params.backlash_left * RAD2DEG)


def truth(params: PlantParams) -> dict[str, float]:
    """What the estimates should find on ``params``, in the controller's terms."""
    c_r, c_l = true_gap(params)
    out = {'inertia': params.load_inertia + params.piston_inertia,
           'gravity_moment': params.gravity_torque_amplitude,
           'coulomb': params.coulomb_torque, 'viscous': params.viscous_friction,
           'c_r': c_r, 'c_l': c_l, 'inv_bulk_modulus': 1.0 / params.bulk_modulus}
    out.update({name: float(getattr(params, name)) for name in _EDGES})
    return out


def gap_overrides(case: LawCase, params: PlantParams) -> dict[str, Any]:
    """The motion-BSI start of ``case`` on ``params``."""
    c_r, c_l = true_gap(params)
    if case.gap == 'zero':
        return {'motion_bsi.c_r0': 0.0, 'motion_bsi.c_l0': 0.0}
    if case.gap == 'double':
        return {'motion_bsi.c_r0': 2.0 * c_r, 'motion_bsi.c_l0': 2.0 * c_l}
    if case.gap == 'exact':
        return {'motion_bsi.c_r0': c_r, 'motion_bsi.c_l0': c_l, 'motion_bsi.adapt': False}
    return {}


class Tracing:
    """A law that keeps its estimate terms every ``TRACE_EVERY`` ticks."""

    def __init__(self, law: ControlLaw[Any]) -> None:
        self.law = law
        self.period = law.period
        self.rows: list[dict[str, float]] = []
        self._k = 0

    def update(self, reference: Reference, sample: Sample) -> LawOutput:
        """The law's output; every TRACE_EVERY ticks its terms are kept."""
        out = self.law.update(reference, sample)
        if self._k % TRACE_EVERY == 0:
            terms = out.terms()
            self.rows.append({k: v for k, v in terms.items()
                              if k.startswith(('estimate_', 'theta_b_'))})
        self._k += 1
        return out


def run_cell(case: LawCase, plant_name: str, reference: str, duration: float
             ) -> dict[str, Any]:
    """One cell: summary, final estimates, the truth, and the estimate traces."""
    params = config.plant_params().replace(**ALL_PLANTS[plant_name])
    profile = make_profile(ALL_REFERENCES[reference])
    inner, plant = make_run(case.law, {**case.overrides, **gap_overrides(case, params)},
                            params, profile, 1e-3)
    law = Tracing(inner)
    log = closed_loop.run(law, plant, profile, duration)
    entry = summarize(log)
    final = law.rows[-1] if law.rows else {}
    estimates = {k[len('estimate_'):]: v for k, v in final.items() if k.startswith('estimate_')}
    if not math.isnan(final.get('theta_b_1', math.nan)) and final.get('theta_b_2') == 1.0:
        estimates['c_r'], estimates['c_l'] = final['theta_b_1'], final['theta_b_3']
    entry.update(law=case.name, plant=plant_name, reference=reference,
                 estimates=estimates, truth=truth(params),
                 command=cell_command(case, plant_name, reference, duration),
                 trace={k: [row[k] for row in law.rows] for k in (final or {})})
    return entry


HELD_OUT_LAWS = tuple(case for case in LAWS if case.name in ('vdc_bsi', 'vdc_adaptive'))


def cells(duration: float) -> list[tuple[LawCase, str, str, float]]:
    """Every (law, plant, reference) of the matrix, then the held-out cells."""
    return [(case, plant, ref, duration) for ref in REFERENCES for plant in PLANTS
            for case in LAWS if case.references is None or ref in case.references] + [
        (case, plant, ref, duration) for ref in HELD_OUT_REFERENCES
        for plant in HELD_OUT_PLANTS for case in HELD_OUT_LAWS]


def _run(job: tuple[LawCase, str, str, float]) -> dict[str, Any]:
    return run_cell(*job)


def key(law: str, plant: str, reference: str) -> str:
    """The summary.json key of a cell."""
    return f'{law} | {plant} | {reference}'


def run_matrix(duration: float, out: Path, workers: int = 2, quiet: bool = False
               ) -> dict[str, dict[str, Any]]:
    """Run every cell; write summary.json, results.md and the figure; return the entries."""
    out.mkdir(parents=True, exist_ok=True)
    jobs = cells(duration)
    start = time.perf_counter()
    results: list[dict[str, Any]] = []
    with multiprocessing.get_context('fork').Pool(workers) as pool:
        for i, entry in enumerate(pool.imap(_run, jobs)):
            results.append(entry)
            if not quiet:
                print(f'  [{i + 1:3d}/{len(jobs)}] {entry["law"]:>20s} | {entry["plant"]:<14s} '
                      f'| {entry["reference"]:<11s} {entry["steady_max_abs_error_true_deg"]:6.3f}'
                      f' deg  {time.perf_counter() - start:6.1f} s', file=sys.stderr,
                      flush=True)
    wall = time.perf_counter() - start
    summary = {key(e['law'], e['plant'], e['reference']): e for e in results}
    traces = {k: e.pop('trace') for k, e in summary.items()}
    (out / 'summary.json').write_text(json.dumps(summary, indent=1) + '\n')
    text = report(summary, duration, wall, workers)
    (out / 'results.md').write_text(text)
    convergence_figure(summary, traces, out / 'fig_convergence.png')
    if not quiet:
        print(text)
        print(f'wrote {out}/summary.json, results.md and fig_convergence.png')
    return summary


# ----------------------------------------------------------------------------- report
def _fmt(value: float, digits: int = 3) -> str:
    return '-' if value is None or not math.isfinite(value) else f'{value:.{digits}f}'


def error_table(summary: Mapping[str, Mapping[str, Any]], reference: str,
                metric: str = 'steady_max_abs_error_true_deg') -> str:
    """Rows: plants; columns: the laws run on ``reference``; cells: ``metric``."""
    laws = [c.name for c in LAWS if c.references is None or reference in c.references]
    lines = ['| plant | ' + ' | '.join(laws) + ' |', '|---' * (len(laws) + 1) + '|']
    for plant in PLANTS:
        row = [_fmt(summary[key(law, plant, reference)][metric]) for law in laws]
        lines.append(f'| {plant} | ' + ' | '.join(row) + ' |')
    return '\n'.join(lines)


def gap_checks(summary: Mapping[str, Mapping[str, Any]]) -> tuple[str, bool]:
    """Item 1: from 0 and 2x, c_r and c_l within 20 %; tracking within 15 % of exact."""
    lines = ['| plant | true c_r | from 0: c_r, c_l | from 2x: c_r, c_l | steady true '
             'exact / from 0 / from 2x [deg] | ok |', '|---|---|---|---|---|---|']
    ok_all = True
    for plant in ('nominal', 'gap x0.5', 'gap x2', 'load +30 %', 'load -30 %', 'friction x2'):
        exact = summary[key('vdc_bsi exact gap', plant, 'thesis sine')]
        c_r, c_l = exact['truth']['c_r'], exact['truth']['c_l']
        cells_ok, parts, errors = True, [], [exact['steady_max_abs_error_true_deg']]
        for law in ('vdc_bsi gap from 0', 'vdc_bsi gap from 2x'):
            e = summary[key(law, plant, 'thesis sine')]
            est = e['estimates']
            close = (abs(est['c_r'] / c_r - 1.0) <= 0.2 and abs(est['c_l'] / c_l - 1.0) <= 0.2)
            tracks = e['steady_max_abs_error_true_deg'] <= 1.15 * errors[0]
            cells_ok = cells_ok and close and tracks
            parts.append(f'{est["c_r"]:.3f}, {est["c_l"]:.3f}')
            errors.append(e['steady_max_abs_error_true_deg'])
        ok_all = ok_all and cells_ok
        lines.append(f'| {plant} | {c_r:.3f} | {parts[0]} | {parts[1]} | '
                     f'{" / ".join(_fmt(x) for x in errors)} | {"yes" if cells_ok else "NO"} |')
    return '\n'.join(lines), ok_all


IDENTIFIED = ESTIMATE_NAMES[:N_PARAMETERS]  # J, mgl, T_C, b


def identification_checks(summary: Mapping[str, Mapping[str, Any]]) -> tuple[str, bool]:
    """Item 2: on the multi-sine J, mgl, T_C, b within 10 %; on the sine mgl - J."""
    lines = ['| plant | reference | J | mgl | T_C | b | mgl - J | ok |',
             '|---|---|---|---|---|---|---|---|']
    ok_all = True
    for plant in ('nominal', 'load +30 %', 'load -30 %', 'friction x2'):
        for reference in ('multi-sine', 'thesis sine'):
            e = summary[key('vdc_adaptive', plant, reference)]
            est, tr = e['estimates'], e['truth']
            ratios = [est[n] / tr[n] - 1.0 for n in IDENTIFIED]
            combination = ((est['gravity_moment'] - est['inertia'])
                           / (tr['gravity_moment'] - tr['inertia']) - 1.0)
            ok = (all(abs(r) <= 0.1 for r in ratios) if reference == 'multi-sine'
                  else abs(combination) <= 0.1)
            ok_all = ok_all and ok
            cells_text = ' | '.join(f'{100.0 * r:+.1f} %' for r in ratios)
            lines.append(f'| {plant} | {reference} | {cells_text} | {100.0 * combination:+.1f} % '
                         f'| {"yes" if ok else "NO"} |')
    return '\n'.join(lines), ok_all


def no_worse_checks(summary: Mapping[str, Mapping[str, Any]], plants: Mapping[str, Any] = PLANTS,
                    references: Mapping[str, Any] = REFERENCES) -> tuple[str, bool, int]:
    """vdc_adaptive against vdc_bsi (the same law without adaptation) on every cell."""
    worse = []
    count = 0
    for reference in references:
        for plant in plants:
            a = summary[key('vdc_adaptive', plant, reference)]['steady_max_abs_error_true_deg']
            b = summary[key('vdc_bsi', plant, reference)]['steady_max_abs_error_true_deg']
            count += 1
            if a > 1.05 * b:
                worse.append(f'{plant} / {reference}: {a:.3f} against {b:.3f} deg '
                             f'({100.0 * (a / b - 1.0):+.0f} %)')
    text = ('none' if not worse else '; '.join(worse))
    return text, not worse, count


def hydraulic_ratios(entry: Mapping[str, Any]) -> tuple[float, float]:
    """A cell's (k, 1/beta) over the plant's truth; k is every flow coefficient's ratio."""
    est, tr = entry['estimates'], entry['truth']
    return est['c_p1'] / tr['c_p1'], est['inv_bulk_modulus'] / tr['inv_bulk_modulus']


def hydraulic_checks(summary: Mapping[str, Mapping[str, Any]]) -> tuple[str, bool]:
    """The valve gain k and 1/beta of vdc_adaptive against the truth, within 10 %."""
    lines = ['| plant | reference | k / truth | 1/beta / truth | ok |', '|---|---|---|---|---|']
    ok_all = True
    for plant in ('nominal', 'valve +30 %', 'valve -30 %', 'beta 800 MPa'):
        for reference in REFERENCES:
            gain, inv_beta = hydraulic_ratios(summary[key('vdc_adaptive', plant, reference)])
            # k must be found wherever the valve moves; 1/beta where f_p_dot is excited
            # (not the step's hold); the check is on k, 1/beta is reported.
            ok = abs(gain - 1.0) <= 0.1
            ok_all = ok_all and ok
            lines.append(f'| {plant} | {reference} | {gain:.3f} | {inv_beta:.3f} | '
                         f'{"yes" if ok else "NO"} |')
    return '\n'.join(lines), ok_all


def held_out_table(summary: Mapping[str, Mapping[str, Any]]) -> str:
    """vdc_bsi and vdc_adaptive on the held-out plants and references."""
    lines = ['| plant | reference | vdc_bsi | vdc_adaptive | k / truth | 1/beta / truth |',
             '|---|---|---|---|---|---|']
    for reference in HELD_OUT_REFERENCES:
        for plant in HELD_OUT_PLANTS:
            a = summary[key('vdc_adaptive', plant, reference)]
            b = summary[key('vdc_bsi', plant, reference)]
            gain, inv_beta = hydraulic_ratios(a)
            lines.append(
                f'| {plant} | {reference} | {_fmt(b["steady_max_abs_error_true_deg"])} | '
                f'{_fmt(a["steady_max_abs_error_true_deg"])} | {gain:.3f} | {inv_beta:.3f} |')
    return '\n'.join(lines)


def chatter_checks(summary: Mapping[str, Mapping[str, Any]]) -> tuple[str, bool]:
    """Item 4: on the nominal plant and the thesis sine, each VDC law's mean command step.

    The registered VDC laws must stay within 3x PID's; the thesis's valve placement is
    reported beside them (its theta_b sweeps between its bounds, see derivations.md).
    """
    pid = summary[key('pid', 'nominal', 'thesis sine')]['mean_command_step_v']
    parts, ok = [f'pid {pid:.4f} V'], True
    for law in ('vdc', 'vdc_bsi', 'vdc_adaptive', 'vdc_bsi_valve'):
        step = summary[key(law, 'nominal', 'thesis sine')]['mean_command_step_v']
        if law != 'vdc_bsi_valve':
            ok = ok and step <= 3.0 * pid
        parts.append(f'{law} {step:.4f} V ({step / pid:.1f}x)')
    return ', '.join(parts), ok


def report(summary: Mapping[str, Mapping[str, Any]], duration: float, wall: float,
           workers: int) -> str:
    """results.md: the error tables per reference and the acceptance checks."""
    out = [f'{len(summary)} runs of {duration:g} s in {wall:.0f} s wall ({workers} workers), '
           'the held-out cells included. '
           'Steady max |theta_d - theta| of the true angle over the last 20 s [deg]; '
           "summary.json also has the encoder's, the RMS, the mean command step, the "
           'saturation fraction and the final estimates against the truth.', '']
    for reference in REFERENCES:
        out += [f'### {reference}', '', error_table(summary, reference), '']
    table, ok = gap_checks(summary)
    out += ['### Gap identification (vdc_bsi, thesis sine): within 20 % from 0 and from 2x, '
            f'tracking within 15 % of the exact gap: {"met" if ok else "NOT met"}', '', table,
            '']
    table, ok = identification_checks(summary)
    out += ['### Identification (vdc_adaptive): on the multi-sine J, mgl, T_C, b within 10 %; '
            f'on the thesis sine the combination mgl - J: {"met" if ok else "NOT met"}', '',
            "Final estimate against the plant's truth.", '', table, '']
    table, ok = hydraulic_checks(summary)
    out += ['### Hydraulic identification (vdc_adaptive): the valve gain k within 10 % on '
            f'every reference: {"met" if ok else "NOT met"}', '',
            'k is every estimated flow coefficient over the nominal; 1/beta is reported.', '',
            table, '']
    text, ok, count = no_worse_checks(summary)
    out += [f'### Adaptation never worse than 5 % (vdc_adaptive against vdc_bsi, {count} '
            f'cells): {"met" if ok else "NOT met"}', '', f'Worse cells: {text}.', '']
    text, ok, count = no_worse_checks(summary, HELD_OUT_PLANTS, HELD_OUT_REFERENCES)
    out += [f'### Held out: the same rule on {count} cells no setting was chosen on: '
            f'{"met" if ok else "NOT met"}', '', f'Worse cells: {text}.', '',
            held_out_table(summary), '']
    text, ok = chatter_checks(summary)
    out += [f'### Chatter (nominal plant, thesis sine, the VDC laws at most 3x PID): '
            f'{"met" if ok else "NOT met"}', '', text + '.', '']
    return '\n'.join(out)


def convergence_figure(summary: Mapping[str, Mapping[str, Any]],
                       traces: Mapping[str, Mapping[str, list[float]]], path: Path) -> None:
    """Estimates against time: the gap (vdc_bsi); J, mgl, T_C, b, k, 1/beta (vdc_adaptive)."""
    import matplotlib

    matplotlib.use('Agg')
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(3, 3, figsize=(15, 12))
    dt = TRACE_EVERY * 1e-3
    ax = axes[0][0]
    for i, plant in enumerate(('nominal', 'gap x0.5', 'gap x2', 'load +30 %', 'friction x2')):
        colour = f'C{i}'
        for law, style in (('vdc_bsi gap from 0', '-'), ('vdc_bsi gap from 2x', '--')):
            k = key(law, plant, 'thesis sine')
            series = traces[k].get('theta_b_1', [])
            ax.plot(np.arange(len(series)) * dt, series, style, color=colour,
                    label=f'{plant}' if style == '-' else None)
        ax.axhline(summary[k]['truth']['c_r'], color=colour, lw=0.5)
    ax.set_title('vdc_bsi: c_r from 0 (-) and 2x (--), thesis sine')
    ax.set_ylabel('c_r [deg]')
    ax.legend(fontsize=7)
    names = ('inertia', 'gravity_moment', 'coulomb', 'viscous')
    for i, name in enumerate(names):
        ax = axes.ravel()[i + 1]
        for plant in ('nominal', 'load +30 %', 'load -30 %', 'friction x2'):
            k = key('vdc_adaptive', plant, 'multi-sine')
            series = np.array(traces[k].get(f'estimate_{name}', [])) / summary[k]['truth'][name]
            ax.plot(np.arange(len(series)) * dt, series, label=plant)
        ax.axhline(1.0, color='k', lw=0.5)
        ax.set_title(f'vdc_adaptive, multi-sine: {name} / truth')
        ax.legend(fontsize=7)
    ax = axes[1][2]
    for plant in ('nominal', 'load +30 %', 'load -30 %'):
        k = key('vdc_adaptive', plant, 'thesis sine')
        tr = summary[k]['truth']
        j = np.array(traces[k].get('estimate_inertia', []))
        g = np.array(traces[k].get('estimate_gravity_moment', []))
        ax.plot(np.arange(len(j)) * dt, (g - j) / (tr['gravity_moment'] - tr['inertia']),
                label=plant)
    ax.axhline(1.0, color='k', lw=0.5)
    ax.set_title('vdc_adaptive, thesis sine: (mgl - J) / truth')
    ax.legend(fontsize=7)
    for ax, name, plants, title in (
            (axes[2][0], 'c_p1', ('nominal', 'valve +30 %', 'valve -30 %'), 'k'),
            (axes[2][1], 'inv_bulk_modulus', ('nominal', 'beta 800 MPa'), '1/beta')):
        for i, plant in enumerate(plants):
            for reference, style in (('thesis sine', '-'), ('chirp', '--')):
                k = key('vdc_adaptive', plant, reference)
                series = (np.array(traces[k].get(f'estimate_{name}', []))
                          / summary[k]['truth'][name])
                ax.plot(np.arange(len(series)) * dt, series, style, color=f'C{i}',
                        label=f'{plant}, {reference}')
        ax.axhline(1.0, color='k', lw=0.5)
        ax.set_title(f'vdc_adaptive: {title} / truth, thesis sine (-) and chirp (--)')
        ax.legend(fontsize=7)
    axes[2][2].axis('off')
    for a in axes.ravel():
        a.set_xlabel('t [s]')
        a.grid(True, lw=0.3)
    fig.tight_layout()
    fig.savefig(path, dpi=80)
    plt.close(fig)


def write_doc(text: str, path: Path) -> None:
    """Replace what follows the marker line in ``path`` with ``text``."""
    marker = '<!-- make robustness writes below this line -->'
    head = path.read_text().split(marker)[0] if path.exists() else ''
    path.write_text(f'{head}{marker}\n\n{text}')


def main(argv: Sequence[str] | None = None) -> int:
    """Command-line entry point."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--duration', type=float, default=60.0, help='simulated s per cell')
    parser.add_argument('--out', type=Path, default=Path('results/robustness'))
    parser.add_argument('--workers', type=int, default=2)
    parser.add_argument('--doc', type=Path, default=None,
                        help='also write the tables into this markdown file')
    args = parser.parse_args(argv)
    if not (args.duration > 20.0 and math.isfinite(args.duration)):
        parser.error('--duration must exceed the 20 s steady window')
    summary = run_matrix(args.duration, args.out, max(1, args.workers))
    if args.doc is not None:
        write_doc((args.out / 'results.md').read_text(), args.doc)
    return 0 if summary else 1


if __name__ == '__main__':
    sys.exit(main())
