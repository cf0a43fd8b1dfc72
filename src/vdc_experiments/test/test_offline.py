"""The offline experiment command: runs from the registry, files, keys, table."""

import json
import math

import numpy as np
import pytest

from vdc_common.runlog import RunLog
from vdc_controller import registry
from vdc_experiments import offline
from vdc_experiments.report import SUMMARY_KEYS


def test_runs_are_the_registered_laws_then_the_variants(monkeypatch):
    names = [spec.name for spec in offline.default_runs()]
    assert names == [*registry.names(), 'vdc_bsi_valve', 'vdc_eq3_20']
    assert names[:4] == ['pid', 'vdc', 'vdc_bsi', 'vdc_adaptive']
    assert [spec.name for spec in offline.RUNS] == names
    assert all(spec.description for spec in offline.RUNS)
    # A law registered later (a plug-in) is run too, described by its registry line.
    spec = registry.get('pid')
    toy = registry.LawSpec('toy_pid', 'a PID under another name', spec.configure, spec.create)
    monkeypatch.setitem(registry.LAWS, 'toy_pid', toy)
    runs = {s.name: s for s in offline.default_runs()}
    assert runs['toy_pid'].law == 'toy_pid'
    assert runs['toy_pid'].description == 'a PID under another name'


def test_short_offline_run_writes_summary_table_and_figures(tmp_path):
    summary = offline.run_experiment(4.0, tmp_path, workers=2, quiet=True)
    data = json.loads((tmp_path / 'summary.json').read_text())
    assert list(data) == [spec.name for spec in offline.default_runs()]
    for name in registry.names():
        assert set(SUMMARY_KEYS) <= set(data[name])
        assert math.isfinite(data[name]['mu_s'])
    assert data['pid']['theta_b_final'] is None
    assert len(data['vdc_bsi']['theta_b_final']) == 3
    assert data['vdc_bsi_valve']['law'] == 'vdc_bsi'
    assert summary.keys() == data.keys()
    for name in data:
        assert (tmp_path / f'fig_{name}.png').stat().st_size > 10_000
        log = RunLog.load(tmp_path / f'{name}.npz')
        assert len(log) == 4000 and np.all(np.isfinite(log.theta_true))
    assert (tmp_path / 'fig_error_comparison.png').exists()
    text = (tmp_path / 'results.md').read_text()
    assert '| vdc_bsi |' in text and 'real time' in text


def test_command_line_validates_its_arguments(capsys):
    try:
        offline.main(['--duration', '-1'])
    except SystemExit as exc:
        assert exc.code == 2
    assert 'duration' in capsys.readouterr().err
    try:
        offline.main(['--only', 'lqr'])
    except SystemExit as exc:
        assert exc.code == 2
    assert 'unknown runs' in capsys.readouterr().err


@pytest.mark.parametrize('args, words', [
    (['--set-controller', 'vdc.lamda=5'], 'unknown parameter vdc.lamda'),
    (['--set-controller', 'motion_bsi.c_r0'], 'expected NAME=VALUE'),
    (['--profile', 'ramp'], 'profile'),
    (['--profile', 'sine', '--set-profile', 'frequency=-1'], 'frequency'),
])
def test_bad_controller_and_profile_overrides_are_named(args, words, capsys):
    with pytest.raises(SystemExit) as exc:
        offline.main(['--duration', '1', *args])
    assert exc.value.code == 2
    assert words in capsys.readouterr().err


def test_a_cell_of_the_robustness_matrix_reruns_from_the_command_line(tmp_path):
    # The overrides reach the plant, the law and the reference: the gap estimate starts
    # at 0 and the reference is the sine at 3 rad/s.
    offline.main(['--duration', '2', '--only', 'vdc_bsi', '--no-plots', '--workers', '1',
                  '--out', str(tmp_path), '--set-controller', 'motion_bsi.c_r0=0.0',
                  '--set-controller', 'motion_bsi.c_l0=0.0', '--set-plant', 'load_mass=191.1',
                  '--profile', 'sine', '--set-profile', 'frequency=3.0'])
    log = RunLog.load(tmp_path / 'vdc_bsi.npz')
    assert log.theta_b1[0] == 0.0 and log.theta_b3[0] == 0.0
    assert log.omega_d[0] == pytest.approx(3.0 * math.radians(10.0))
