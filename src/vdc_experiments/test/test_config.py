"""Parameter files: they load, name a source for every value, and bad files fail clearly."""

import re

import pytest

from trajectory_gen import ThesisSine
from vdc_experiments import config

SOURCE = re.compile(r'#.*(Table|thesis|datasheet|estimate|Appendix|\(\d\.\d+\)|standard|issue|'
                    r'README)', re.IGNORECASE)


def test_config_files_load():
    assert config.plant_params().supply_pressure == 100e5
    assert config.controller_parameters()['law'] == 'vdc_bsi'
    profile = config.reference_profile()
    assert isinstance(profile, ThesisSine)
    for t in (0.0, 1.0, 2.5):
        assert profile(t) == pytest.approx(ThesisSine()(t), abs=1e-8)


def test_missing_section_and_bad_file(tmp_path):
    path = tmp_path / 'x.yaml'
    path.write_text('other_node:\n  ros__parameters: {a: 1}\n')
    with pytest.raises(config.ConfigError, match='vdc_controller.ros__parameters'):
        config.controller_parameters(path)
    path.write_text('a: [1, 2\n')
    with pytest.raises(config.ConfigError, match='x.yaml'):
        config.controller_parameters(path)
    with pytest.raises(config.ConfigError):
        config.controller_parameters(tmp_path / 'missing.yaml')


@pytest.mark.parametrize('name', ['plant.yaml', 'controller.yaml', 'trajectory.yaml',
                                  'bridge.yaml'])
def test_every_value_names_its_source(name):
    text = (config.CONFIG_DIR / name).read_text()
    values = [ln for ln in text.splitlines()
              if re.match(r'\s+\w+:\s*[^\s#]', ln) and 'ros__parameters' not in ln]
    assert len(values) > 5
    missing = [ln.strip() for ln in values if not SOURCE.search(ln)]
    assert not missing, f'{name}: values without a source: {missing}'
