"""One YAML loader for every value a person types: files of config/ and command lines."""

import math
import subprocess
import sys
from pathlib import Path

import pytest
import yaml

from vdc_common import param_files

#: What a person types -> the float it means.
FLOATS = {
    '5e6': 5e6, '2e-12': 2e-12, '-3E+2': -300.0, '.5': 0.5, '-.5': -0.5, '+1.5e3': 1500.0,
    '5.0e+6': 5e6, '1.': 1.0, '1_000.5': 1000.5, '3.8e-4': 3.8e-4, '1E3': 1000.0,
}


@pytest.mark.parametrize('text', sorted(FLOATS))
def test_a_float_as_a_person_types_it_is_a_float(text):
    value = param_files.parse_value(text)
    assert isinstance(value, float) and value == FLOATS[text], (text, value)
    assert param_files.load(f'x: {text}') == {'x': FLOATS[text]}


def test_pyyaml_alone_reads_them_as_strings():
    # Why the loader exists: YAML 1.1 wants a dot and a signed exponent.
    assert yaml.safe_load('x: 5e6') == {'x': '5e6'}
    assert yaml.safe_load('x: 2e-12') == {'x': '2e-12'}


@pytest.mark.parametrize(('text', 'expected'), [
    ('100', 100), ('-7', -7), ('0', 0), ('true', True), ('false', False),
    ('[1, 2e-3, .5]', [1, 2e-3, 0.5]), ('vdc_bsi', 'vdc_bsi'), ('1e', '1e'), ('e6', 'e6'),
    ('1.2.3', '1.2.3'), ('{a: 1}', '{a: 1}'), ('', ''), ("'5e6'", "'5e6'"),
])
def test_integers_stay_integers_and_other_text_stays_text(text, expected):
    value = param_files.parse_value(text)
    assert value == expected and type(value) is type(expected), (text, value)


def test_infinity_and_nan_keep_their_yaml_spellings():
    assert param_files.parse_value('.inf') == math.inf
    assert param_files.parse_value('-.inf') == -math.inf
    assert math.isnan(param_files.parse_value('.nan'))


def test_a_quoted_number_in_a_file_stays_a_string():
    assert param_files.load("a: '5e6'\nb: \"2e-12\"") == {'a': '5e6', 'b': '2e-12'}


def test_the_safe_loader_itself_is_unchanged():
    param_files.load('x: 5e6')
    assert yaml.safe_load('x: 5e6') == {'x': '5e6'}


def test_a_parameter_file_with_exponents_reads_as_floats(tmp_path):
    path = tmp_path / 'plant.yaml'
    path.write_text('hydraulic_plant_sim:\n  ros__parameters:\n'
                    '    supply_pressure: 5e6\n    leakage_coefficient: 2e-12\n'
                    '    load_mass: 100\n')
    params = param_files.load_file(path)['hydraulic_plant_sim']['ros__parameters']
    assert params == {'supply_pressure': 5e6, 'leakage_coefficient': 2e-12, 'load_mass': 100}


def test_every_config_file_reads_the_same_numbers_as_before():
    # The stricter YAML 1.1 floats are a subset: the files' values do not change.
    for path in sorted(Path(param_files.CONFIG_DIR).glob('*.yaml')):
        assert param_files.load_file(path) == yaml.safe_load(path.read_text()), path


@pytest.mark.parametrize('value', ['5e6', '2.1e7', '-.5e1', '100'])
def test_the_offline_command_line_takes_the_help_text_s_example(tmp_path, value):
    # `--set-plant supply_pressure=5e6` is the --help text's own example: typed as is.
    root = Path(__file__).resolve().parents[3]
    src = ':'.join(str(p) for p in sorted((root / 'src').iterdir()) if p.is_dir())
    out = subprocess.run(
        [sys.executable, '-m', 'vdc_experiments.offline', '--set-plant',
         f'supply_pressure={value}', '--only', 'pid', '--duration', '0.05', '--no-plots',
         '--workers', '1', '--out', str(tmp_path)],
        capture_output=True, text=True, env={'PYTHONPATH': src, 'PATH': '/usr/bin:/bin'},
        timeout=300)
    assert out.returncode in (0, 2), out.stderr
    if float(value) > 0:
        assert out.returncode == 0, out.stderr
        assert (tmp_path / 'summary.json').exists()
    else:  # a negative supply pressure: refused by its range, named, not as a string
        assert 'supply_pressure' in out.stderr and 'str' not in out.stderr, out.stderr
