"""The valve guard's fail-safes, against the rules of its docstring (moved from the bridge)."""

import math

import pytest

from vdc_common.valve_guard import Latch, OnReject, SafetyError, SafetyLimits, ValveGuard


def guard(on_reject: OnReject = OnReject.FORGET) -> ValveGuard:
    g = ValveGuard(SafetyLimits(), on_reject)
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


def test_forget_a_rejection_engages_the_deadman_at_once():
    # The bridge: the last valid command is forgotten; the dead-man counts the drop.
    g = guard(OnReject.FORGET)
    g.on_command(4.0, 0.0)
    assert g.output(0.0) == 4.0 and not g.deadman
    g.on_command(math.nan, 0.001)
    assert g.output(0.001) == 0.0 and g.deadman and g.deadman_events == 1
    assert g.command_age(0.001) == math.inf


def test_zero_a_rejection_holds_zero_while_the_deadman_times_the_last_valid_command():
    # The simulator node: 0 V in the command's place, no dead-man event for a rejection.
    g = guard(OnReject.ZERO)
    g.on_command(4.0, 0.0)
    assert g.output(0.0) == 4.0
    assert not g.on_command(math.inf, 0.005) and g.rejected == 1
    assert g.output(0.006) == 0.0 and not g.deadman and g.deadman_events == 0
    assert g.command_age(0.006) == pytest.approx(0.006)
    assert g.on_command(1.0, 0.010) and g.output(0.010) == 1.0  # the next valid one acts
    assert g.output(0.0301) == 0.0 and g.deadman and g.deadman_events == 1


def test_keep_a_rejection_leaves_the_last_valid_command_in_force():
    # The emulated I/O board: a bad datagram is dropped and counted; the dead-man still acts.
    g = guard(OnReject.KEEP)
    g.on_command(4.0, 0.0)
    assert not g.on_command(50.0, 0.005) and g.rejected == 1
    assert g.output(0.006) == 4.0 and g.output(0.020) == 4.0
    assert g.output(0.0201) == 0.0 and g.deadman_events == 1


def test_deadman_events_count_only_while_enabled():
    g = ValveGuard(SafetyLimits())
    g.on_command(1.0, 0.0)
    g.output(0.0)
    assert g.output(1.0) == 0.0 and g.deadman and g.deadman_events == 0


def test_valid_is_the_command_check():
    g = guard()
    assert g.valid(10.0) and g.valid(-10.0) and g.valid(0.0)
    assert not any(g.valid(v) for v in (math.nan, math.inf, 10.0001))
    assert g.rejected == 0  # checking counts nothing
