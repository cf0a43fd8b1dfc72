"""Presets and flat parameters: Table 4.1, config/controller.yaml, bad values."""

import dataclasses
import math
from pathlib import Path

import pytest
import yaml

from vdc_controller import presets
from vdc_controller.backlash import BacklashInverseGains
from vdc_controller.errors import ControllerError
from vdc_controller.pid import PidController
from vdc_controller.vdc import VdcController, VdcGains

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


def test_laws_build_the_right_controllers():
    flat = yaml_flat()
    assert isinstance(presets.make_controller('pid', flat, 1e-3), PidController)
    vdc = presets.make_controller('vdc', flat, 1e-3)
    assert isinstance(vdc, VdcController) and vdc.config.bsi_placement == 'none'
    bsi = presets.vdc_config('vdc_bsi', flat)
    assert bsi.bsi_placement == 'motion' and not bsi.adaptation.enabled
    assert presets.vdc_config('vdc_adaptive', flat).adaptation.enabled
    valve = presets.vdc_config('vdc_bsi', {**flat, 'bsi_placement': 'valve'})
    assert valve.gains.lam == presets.THESIS_BSI_LAMBDA  # Table 4.1 lambda with BSI


@pytest.mark.parametrize('name, value, words', [
    ('pid.kp', -1.0, 'pid.kp'),
    ('vdc.k_fp', -6e-8, 'vdc.k_fp'),
    ('bsi.gamma', [0.02, 2.5, 0.02], r'bsi.gamma\[1\]'),
    ('bsi.theta_b0', [0.05, 0.05, -0.05], r'theta_b0\[1\].*outside'),
    ('motion_bsi.c_r0', 0.5, 'motion_bsi.c_r0.*outside'),
    ('vdc.lam', 'fast', 'vdc.lam.*number'),
    ('bsi.adapt', 1, 'bsi.adapt.*bool'),
    ('bsi.gamma', [0.02, 0.02], 'bsi.gamma.*3'),
    ('vdc.lamda', 5.0, 'unknown parameter vdc.lamda'),
    ('bsi_placement', 'shaft', 'bsi_placement'),
])
def test_bad_values_are_rejected_with_the_parameter_name(name, value, words):
    flat = {**yaml_flat(), name: value}
    with pytest.raises(ControllerError, match=words):
        presets.vdc_config('vdc_bsi', flat) if not name.startswith('pid') else \
            presets.pid_gains(flat)


def test_unknown_law():
    with pytest.raises(ControllerError, match='law'):
        presets.vdc_config('lqr', {})
