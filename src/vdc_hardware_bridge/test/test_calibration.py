"""Calibration (raw <-> SI) and the valve guard's fail-safes, against their definitions."""

import math

import pytest
from hypothesis import given
from hypothesis import strategies as st

from vdc_common.valve_guard import Latch, SafetyError, SafetyLimits, ValveGuard
from vdc_hardware_bridge.calibration import Calibration, CalibrationError

CAL = Calibration()


def test_encoder_counts_follow_the_definition():
    assert CAL.angle(1024) == pytest.approx(math.pi / 2)
    shifted = Calibration(zero_offset=100)
    assert shifted.angle(100) == 0.0 and shifted.counts(0.0) == 100
    assert CAL.counts(CAL.angle(-777)) == -777


@given(p=st.floats(0.0, 25e6))
def test_pressure_round_trip_is_within_half_a_code(p):
    codes = CAL.pressure_codes(p, p, p)
    back = CAL.pressures(*codes)
    assert all(abs(b - p) <= 0.5 * CAL.supply_scale + 1e-6 for b in back)


def test_pressure_codes_saturate_like_an_adc():
    assert CAL.pressure_codes(-1e5, 3e7, 1e5)[:2] == (0, 65535)


@pytest.mark.parametrize('values, words', [
    ({'counts_per_rev': 0}, 'counts_per_rev'),
    ({'counts_per_rev': 4096.5}, 'integer'),
    ({'a_scale': -1.0}, 'calibration.a_scale'),
    ({'b_offset': math.nan}, 'calibration.b_offset'),
    ({'gain': 1.0}, 'unknown calibration parameter'),
])
def test_bad_calibration_is_named(values, words):
    with pytest.raises(CalibrationError, match=words):
        Calibration.from_mapping(values)


def guard() -> ValveGuard:
    g = ValveGuard(SafetyLimits())
    g.enabled = True
    return g


def test_deadman_drops_to_zero_after_the_timeout():
    g = guard()
    assert g.output(0.0) == 0.0  # nothing yet
    assert g.on_command(3.0, 1.0)
    assert g.output(1.0) == 3.0 and g.output(1.0199) == 3.0
    assert g.output(1.0201) == 0.0 and g.deadman_events == 1
    assert g.on_command(2.0, 1.1) and g.output(1.1) == 2.0


@pytest.mark.parametrize('bad', [math.nan, math.inf, -math.inf, 10.0001, -50.0])
def test_invalid_commands_never_reach_the_valve(bad):
    g = guard()
    g.on_command(4.0, 0.0)
    assert not g.on_command(bad, 0.001)
    assert g.output(0.001) == 0.0 and g.rejected == 1  # and the old 4 V is not replayed


def test_output_disabled_means_zero():
    g = guard()
    g.on_command(4.0, 0.0)
    g.enabled = False
    assert g.output(0.0) == 0.0


def test_latched_fault_needs_an_explicit_clear_once_the_cause_is_gone():
    g = guard()
    g.on_command(4.0, 0.0)
    assert g.on_sample(0.2, 2.3e7) == Latch.SUPPLY_OVERPRESSURE
    assert g.output(0.001) == 0.0
    assert g.on_sample(0.2, 1.0e7) == Latch.NONE and g.output(0.002) == 0.0  # still latched
    assert g.on_sample(2.0, 1.0e7) == Latch.ANGLE_LIMIT
    ok, text = g.clear(2.0, 1.0e7)
    assert not ok and 'ANGLE_LIMIT' in text
    ok, text = g.clear(0.2, 1.0e7)
    assert ok and g.latched == Latch.NONE
    assert g.output(0.003) == 0.0  # a fresh command is needed first
    g.on_command(1.0, 0.004)
    assert g.output(0.004) == 1.0


@pytest.mark.parametrize('changes, words', [
    ({'command_timeout': 0.0}, 'safety.command_timeout'),
    ({'voltage_limit': 12.0}, 'safety.voltage_limit'),
    ({'supply_pressure_max': -1.0}, 'safety.supply_pressure_max'),
    ({'angle_min': 1.0, 'angle_max': 0.5}, 'angle_min < angle_max'),
])
def test_bad_limits_are_named(changes, words):
    with pytest.raises(SafetyError, match=words):
        SafetyLimits(**changes).validate()
