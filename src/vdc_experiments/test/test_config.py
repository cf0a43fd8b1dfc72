"""Parameter files: they load, name a source for every value, and bad files fail clearly."""

import os
import re
from pathlib import Path

import pytest

from trajectory_gen import ThesisSine
from vdc_experiments import config

SOURCE = re.compile(r'#.*(Table|thesis|datasheet|estimate|Appendix|\(\d\.\d+\)|standard|design|'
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
                                  'bridge.yaml', 'common.yaml', 'realtime.yaml'])
def test_every_value_names_its_source(name):
    text = (config.CONFIG_DIR / name).read_text()
    values = [ln for ln in text.splitlines()
              if re.match(r'\s+[\w.]+:\s*[^\s#]', ln) and 'ros__parameters' not in ln]
    assert len(values) >= (2 if name == 'common.yaml' else 5)
    missing = [ln.strip() for ln in values if not SOURCE.search(ln)]
    assert not missing, f'{name}: values without a source: {missing}'


def test_common_settings_are_stated_once_in_common_yaml():
    assert config.common_parameters() == {'mode': 'lockstep', 'control_period': 0.001}
    for name in ('plant.yaml', 'controller.yaml', 'trajectory.yaml', 'bridge.yaml'):
        text = (config.CONFIG_DIR / name).read_text()
        stated = [ln.strip() for ln in text.splitlines()
                  if re.match(r'\s+(sim\.)?(mode|control_period):', ln)]
        assert not stated, f'{name} restates a common.yaml setting: {stated}'


def test_a_node_sees_the_common_settings_as_ros_merges_them(tmp_path):
    # ROS applies common.yaml's /**, then the node file's /**, then its own section.
    common = tmp_path / 'common.yaml'
    common.write_text('/**:\n  ros__parameters: {mode: lockstep, control_period: 0.001}\n')
    own = tmp_path / 'node.yaml'
    own.write_text('/**:\n  ros__parameters: {control_period: 0.002, x: 1}\n'
                   'my_node:\n  ros__parameters: {x: 2, s: {y: 3}}\n')
    flat = config.load_node_parameters(own, 'my_node', common=common)
    assert flat == {'mode': 'lockstep', 'control_period': 0.002, 'x': 2, 's.y': 3}
    assert config.load_node_parameters(own, 'my_node', common=None) == {
        'control_period': 0.002, 'x': 2, 's.y': 3}
    # By default the common file is config/common.yaml: the nodes' own files get its values.
    plant = config.load_node_parameters(config.CONFIG_DIR / 'plant.yaml', 'hydraulic_plant_sim')
    assert plant['mode'] == 'lockstep' and plant['control_period'] == 0.001


def test_node_settings_leave_the_common_ones_out():
    flat = config.controller_parameters()
    assert 'mode' not in flat and 'control_period' not in flat
    assert 'mode' not in config.trajectory_parameters()
    settings = config.plant_settings()
    assert settings['initial_angle'] == 0.20943951 == config.plant_initial_angle()
    assert settings['command_timeout'] == 0.02
    assert 'mode' not in settings and 'control_period' not in settings


def test_bad_common_file_is_named(tmp_path):
    path = tmp_path / 'common.yaml'
    path.write_text('/**:\n  ros__parameters: {mode: lockstep}\n')
    with pytest.raises(config.ConfigError, match='control_period'):
        config.common_parameters(path)
    with pytest.raises(config.ConfigError, match='common.yaml'):
        config.load_node_parameters(config.CONFIG_DIR / 'plant.yaml', 'hydraulic_plant_sim',
                                    common=tmp_path / 'missing' / 'common.yaml')


PROFILE_NS = {'d': 'http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles'}


def profile_root(path: Path):
    """The root element of a Fast DDS XML profile."""
    import xml.etree.ElementTree as ET

    return ET.parse(path).getroot()


def profile_transports(path):
    """The Fast DDS profile's default participant: (builtin transports on, its transports)."""
    ns = PROFILE_NS
    root = profile_root(path)
    participant = root.find('d:profiles/d:participant[@is_default_profile="true"]', ns)
    builtin = participant.findtext('d:rtps/d:useBuiltinTransports', namespaces=ns)
    ids = [e.text for e in participant.findall('d:rtps/d:userTransports/d:transport_id', ns)]
    descriptors = {d.findtext('d:transport_id', namespaces=ns): d
                   for d in root.findall('d:profiles/d:transport_descriptors/'
                                         'd:transport_descriptor', ns)}
    out = []
    for name in ids:
        d = descriptors[name]
        out.append({'type': d.findtext('d:type', namespaces=ns),
                    'send': int(d.findtext('d:sendBufferSize', namespaces=ns)),
                    'receive': int(d.findtext('d:receiveBufferSize', namespaces=ns)),
                    'whitelist': [a.text for a in d.findall('d:interfaceWhiteList/d:address',
                                                            ns)]})
    return builtin, out


def test_dds_environment_names_a_udp_only_profile_with_larger_socket_buffers():
    env = config.dds_environment()
    profile = Path(env['FASTRTPS_DEFAULT_PROFILES_FILE'])
    assert profile.is_absolute() and profile == config.CONFIG_DIR.resolve() / 'fastdds.xml'
    assert 'FASTDDS_BUILTIN_TRANSPORTS' not in env  # the profile decides (dds.env says why)
    builtin, transports = profile_transports(profile)
    assert builtin == 'false'  # no shared memory (docs/faults.md)
    assert [t['type'] for t in transports] == ['UDPv4']
    assert transports[0]['send'] >= 1 << 20 and transports[0]['receive'] >= 1 << 20
    assert transports[0]['whitelist'] == []  # a rig's graph may span hosts


def test_the_localhost_profile_is_the_profile_on_loopback_only():
    """What the tests use (conftest.py): fastdds.xml plus the loopback whitelist."""
    builtin, transports = profile_transports(config.CONFIG_DIR / 'fastdds.xml')
    local_builtin, local = profile_transports(config.CONFIG_DIR / config.LOCALHOST_PROFILE)
    assert local_builtin == builtin
    assert local == [{**t, 'whitelist': ['127.0.0.1']} for t in transports]
    assert os.environ['FASTRTPS_DEFAULT_PROFILES_FILE'] == str(
        (config.CONFIG_DIR / config.LOCALHOST_PROFILE).resolve())
    assert os.environ['ROS_AUTOMATIC_DISCOVERY_RANGE'] != 'LOCALHOST'


def writer_heartbeat(path: Path) -> float:
    """The heartbeat period of a Fast DDS profile's default data_writer [s]."""
    ns = PROFILE_NS
    period = profile_root(path).find(
        'd:profiles/d:data_writer[@is_default_profile="true"]/d:times/d:heartbeatPeriod', ns)
    return int(period.findtext('d:sec', namespaces=ns)) + int(
        period.findtext('d:nanosec', namespaces=ns)) * 1e-9


def test_both_profiles_give_every_writer_a_short_heartbeat():
    """fastdds.xml: with Fast DDS's 3 s the 1 kHz writers stalled their loop (it says why)."""
    period = writer_heartbeat(config.CONFIG_DIR / 'fastdds.xml')
    assert period == writer_heartbeat(config.CONFIG_DIR / config.LOCALHOST_PROFILE)
    assert 0.0 < period <= 0.1


def test_dds_environment_names_a_bad_line(tmp_path):
    path = tmp_path / 'dds.env'
    path.write_text('# comment\n\nA_B=1\nnot a setting\n')
    with pytest.raises(config.ConfigError, match=r'dds.env:4: expected NAME=value'):
        config.dds_environment(path)
    path.write_text('# comment\n\nA_B=x=y\n')
    assert config.dds_environment(path) == {'A_B': 'x=y'}
    path.write_text('P_FILE=p.xml\nQ_FILE=/abs/q.xml\n')
    assert config.dds_environment(path) == {'P_FILE': str(tmp_path.resolve() / 'p.xml'),
                                            'Q_FILE': '/abs/q.xml'}
    with pytest.raises(config.ConfigError, match='missing'):
        config.dds_environment(tmp_path / 'missing')
