"""The viewer layouts parse, and every field they plot exists in the messages."""

import json
import re
import xml.etree.ElementTree as ET
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[3]
MSG = ROOT / 'src' / 'vdc_interfaces' / 'msg'
TOPIC_TYPES = {'/controller_status': 'ControllerStatus', '/pressures': 'ChamberPressures',
               '/encoder': 'Encoder', '/reference': 'Reference', '/valve_command': 'ValveCommand'}


def fields_of(msg: str) -> dict[str, str]:
    out = {}
    for line in (MSG / f'{msg}.msg').read_text().splitlines():
        line = line.split('#', 1)[0].strip()
        if line and '=' not in line:
            kind, name = line.split()[:2]
            out[name] = kind
    return out


def check(topic: str, field: str) -> None:
    assert topic in TOPIC_TYPES, topic
    m = re.fullmatch(r'(\w+)(\[(\d+)\])?', field)
    assert m, field
    kind = fields_of(TOPIC_TYPES[topic]).get(m.group(1))
    assert kind is not None, f'{topic} has no field {m.group(1)}'
    if m.group(2):
        size = re.search(r'\[(\d+)\]', kind)
        assert size and int(m.group(3)) < int(size.group(1)), field


def test_plotjuggler_layout():
    root = ET.parse(ROOT / 'layouts' / 'plotjuggler_experiment.xml').getroot()
    curves = [c.get('name') for c in root.iter('curve')]
    assert len(curves) == 11
    for name in curves:
        topic, field = name.rsplit('/', 1)
        check(topic, field)


def test_foxglove_layout():
    doc = json.loads((ROOT / 'layouts' / 'foxglove_experiment.json').read_text())
    paths = [p['value'] for panel in doc['configById'].values() for p in panel['paths']]
    assert len(paths) == 11
    for path in paths:
        topic, field = path.split('.', 1)
        check(topic, field)


@pytest.mark.parametrize('msg', list(TOPIC_TYPES.values()))
def test_every_message_field_has_a_unit(msg):
    for line in (MSG / f'{msg}.msg').read_text().splitlines():
        code, _, comment = line.partition('#')
        parts = code.split()
        if len(parts) >= 2 and '=' not in code and parts[0] != 'std_msgs/Header':
            assert re.search(r'\[[^\]]+\]', comment), f'no [unit] on: {line}'
