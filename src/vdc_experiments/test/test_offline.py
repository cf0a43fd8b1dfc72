"""The offline experiment command: files, keys, table."""

import json
import math

from vdc_experiments import offline


def test_short_offline_run_writes_summary_table_and_figures(tmp_path):
    summary = offline.run_experiment(4.0, tmp_path, workers=2, quiet=True)
    data = json.loads((tmp_path / 'summary.json').read_text())
    assert set(offline.MAIN_RUNS) <= set(data)
    for name in offline.MAIN_RUNS:
        assert set(offline.SUMMARY_KEYS) <= set(data[name])
        assert math.isfinite(data[name]['mu_s'])
    assert data['pid']['theta_b_final'] is None
    assert len(data['vdc_bsi']['theta_b_final']) == 3
    assert summary.keys() == data.keys()
    for name in data:
        assert (tmp_path / f'fig_{name}.png').stat().st_size > 10_000
        assert (tmp_path / f'{name}.npz').exists()
    assert (tmp_path / 'fig_error_comparison.png').exists()
    text = (tmp_path / 'results.md').read_text()
    assert '| vdc_bsi |' in text and 'real time' in text


def test_command_line_validates_its_arguments(capsys):
    try:
        offline.main(['--duration', '-1'])
    except SystemExit as exc:
        assert exc.code == 2
    assert 'duration' in capsys.readouterr().err
