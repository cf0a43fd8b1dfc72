"""Presets and flat parameters: Table 4.1, config/controller.yaml, bad values."""

import dataclasses
import math
from pathlib import Path

import pytest
import yaml

from vdc_controller import presets
from vdc_controller.backlash import BacklashInverseGains
from vdc_controller.errors import ControllerError
from vdc_controller.vdc import BsiPlacement, ForceRateSource, VdcGains

CONFIG = Path(__file__).resolve().parents[3] / 'config' / 'controller.yaml'


def yaml_flat() -> dict:
    document = yaml.safe_load(CONFIG.read_text())
    return presets.flatten(document['vdc_controller']['ros__parameters'])


def test_table_4_1_pid_in_si():
    assert presets.THESIS_PID.kp == pytest.approx(0.1 * 180 / math.pi)
    assert presets.THESIS_PID.ki == pytest.approx(0.005 * 180 / math.pi)
    assert presets.THESIS_PID.kd == pytest.approx(0.001 * 180 / math.pi)
    g = VdcGains()
    assert (g.lam, g.k_x, g.k_fp) == (5.0, 2e-2, 6e-8)
    assert BacklashInverseGains().gamma == (0.02, 0.02, 0.02)
    assert BacklashInverseGains().k_ag == 0.5


def test_yaml_equals_code_defaults():
    flat = yaml_flat()
    defaults = presets.default_sections()
    for name, value in flat.items():
        section, _, key = name.partition('.')
        if section not in defaults:
            continue
        expected = getattr(defaults[section], key)
        if isinstance(expected, str | bool):
            assert value == expected, name
        else:
            assert value == pytest.approx(expected, rel=1e-6), name
    for section, obj in defaults.items():
        for f in dataclasses.fields(obj):
            if f.name not in ('valve', 'enabled'):
                assert f'{section}.{f.name}' in flat, f'{section}.{f.name} missing in yaml'


def test_vdc_laws_get_their_structure():
    flat = yaml_flat()
    assert presets.vdc_config('vdc', flat).bsi_placement is BsiPlacement.NONE
    bsi = presets.vdc_config('vdc_bsi', flat)
    assert bsi.bsi_placement is BsiPlacement.MOTION and not bsi.adaptation.enabled
    assert presets.vdc_config('vdc_adaptive', flat).adaptation.enabled
    valve = presets.vdc_config('vdc_bsi', {**flat, 'bsi_placement': 'valve'})
    assert valve.bsi_placement is BsiPlacement.VALVE
    assert valve.gains.lam == presets.THESIS_BSI_LAMBDA  # Table 4.1 lambda with BSI


def test_string_choices_become_enums():
    flat = {**yaml_flat(), 'vdc.force_rate_source': 'required'}
    assert presets.vdc_config('vdc', flat).gains.force_rate_source is ForceRateSource.REQUIRED
    # ROS parameters are plain strings, so the defaults are too.
    defaults = presets.default_parameters()
    assert type(defaults['vdc.force_rate_source']) is str
    assert type(defaults['bsi_placement']) is str


def test_mode_and_period_are_not_controller_parameters():
    # Both are every node's: config/common.yaml, not config/controller.yaml.
    assert 'mode' not in yaml_flat() and 'control_period' not in yaml_flat()
    with pytest.raises(ControllerError, match='control_period'):
        presets.pid_gains({'control_period': 0.001})


@pytest.mark.parametrize('name, value, words', [
    ('pid.kp', -1.0, 'pid.kp'),
    ('vdc.k_fp', -6e-8, 'vdc.k_fp'),
    ('bsi.gamma', [0.02, 2.5, 0.02], r'bsi.gamma\[1\]'),
    ('bsi.theta_b0', [0.05, 0.05, -0.05], r'theta_b0\[1\].*outside'),
    ('motion_bsi.c_r0', 1.5, 'motion_bsi.c_r0.*outside'),
    ('vdc.lam', 'fast', 'vdc.lam.*number'),
    ('bsi.adapt', 1, 'bsi.adapt.*bool'),
    ('bsi.gamma', [0.02, 0.02], 'bsi.gamma.*3'),
    ('vdc.lamda', 5.0, 'unknown parameter vdc.lamda'),
    ('bsi_placement', 'shaft', 'bsi_placement'),
    ('vdc.force_rate_source', 'measured', r'vdc.force_rate_source.*one of'),
])
def test_bad_values_are_rejected_with_the_parameter_name(name, value, words):
    flat = {**yaml_flat(), name: value}
    with pytest.raises(ControllerError, match=words):
        presets.vdc_config('vdc_bsi', flat) if not name.startswith('pid') else \
            presets.pid_gains(flat)


def test_unknown_law():
    with pytest.raises(ControllerError, match='law'):
        presets.vdc_config('lqr', {})
