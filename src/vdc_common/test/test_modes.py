"""The run mode: one enum, one parser with a named error."""

import pytest

from vdc_common.modes import Mode, ModeError


def test_parse_names_and_values():
    assert Mode.parse('lockstep') is Mode.LOCKSTEP
    assert Mode.parse(Mode.REALTIME) is Mode.REALTIME
    assert Mode.LOCKSTEP == 'lockstep' and f'{Mode.REALTIME}' == 'realtime'


def test_unknown_mode_names_the_parameter_and_the_choices():
    with pytest.raises(ModeError, match=r"mode = 'fast': must be lockstep \| realtime"):
        Mode.parse('fast')
    with pytest.raises(ValueError, match='target_mode'):
        Mode.parse('x', 'target_mode')
