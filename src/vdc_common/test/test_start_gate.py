"""The lock-step start gate: open once the condition held for ``hold`` seconds in a row."""

import math

import pytest

from vdc_common.start_gate import StartGate


def test_opens_only_after_the_condition_held_for_the_hold_time():
    gate = StartGate(0.5)
    assert not gate.update(False, 0.0)
    assert not gate.update(True, 1.0)  # ready from t = 1.0
    assert not gate.update(True, 1.3)
    assert not gate.update(True, 1.4999)
    assert gate.update(True, 1.5) and gate.opened


def test_a_break_restarts_the_hold():
    gate = StartGate(0.5)
    gate.update(True, 0.0)
    gate.update(True, 0.4)
    assert not gate.update(False, 0.45)  # a subscriber left: start over
    assert not gate.update(True, 0.5)
    assert not gate.update(True, 0.9)
    assert gate.update(True, 1.0)


def test_stays_open_once_opened():
    gate = StartGate(0.5)
    gate.update(True, 0.0)
    assert gate.update(True, 0.5)
    assert gate.update(False, 0.6) and gate.update(False, 100.0)


def test_zero_hold_opens_at_the_first_ready_update():
    gate = StartGate(0.0)
    assert not gate.update(False, 0.0)
    assert gate.update(True, 0.0)


def test_default_hold_is_half_a_second():
    assert StartGate().hold == 0.5


@pytest.mark.parametrize('hold', [-0.1, math.nan, math.inf])
def test_bad_hold_is_refused(hold):
    with pytest.raises(ValueError, match='hold'):
        StartGate(hold)
