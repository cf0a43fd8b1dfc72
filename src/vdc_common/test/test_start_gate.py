"""The start gate: open once the condition held for ``hold`` seconds in a row."""

import math

import pytest

from vdc_common.start_gate import LOCKSTEP_ROLES, Resend, StartGate, realtime_required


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


# ------------------------------------------------- the graph condition (issue 13, defect 2)
class FakeGraph:
    """A GraphView from plain data: node names per topic and counts."""

    def __init__(self, pubs=None, subs=None, counts=None, matched=None):
        self.pubs = pubs or {}
        self.subs = subs or {}
        self.counts = counts or {}
        self.matched = matched or {}

    def publishers(self, topic):
        return self.pubs.get(topic, [])

    def subscribers(self, topic):
        return self.subs.get(topic, [])

    def subscriber_count(self, topic):
        return self.counts.get(topic, 0)

    def matched_publishers(self, topic):
        return self.matched.get(topic, 0)


def complete_graph(**changes):
    data = dict(
        pubs={'valve_command': ['/ctl'], 'reference': ['/traj']},
        subs={'encoder': ['/echo', '/ctl'], 'pressures': ['/echo', '/ctl'],
              'reference': ['/ctl'], '/clock': ['/traj']},
        counts={'encoder': 2, 'pressures': 2, '/clock': 3}, matched={'valve_command': 1})
    data.update(changes)
    return FakeGraph(**data)


def lockstep_gate():
    return StartGate(0.5, roles=LOCKSTEP_ROLES, required={'encoder': 1, 'pressures': 1,
                                                          '/clock': 3})


def test_an_echo_on_the_samples_is_not_a_controller():
    # The deadlock: subscribers on encoder and pressures, no controller yet.
    gate = lockstep_gate()
    echo_only = FakeGraph(subs={'encoder': ['/echo'], 'pressures': ['/echo']},
                          counts={'encoder': 1, 'pressures': 1, '/clock': 3})
    assert not gate.check(echo_only, 0.0) and not gate.check(echo_only, 10.0)
    assert gate.waiting == ['controller (valve_command publisher)',
                            'trajectory (reference publisher)']


def test_the_controller_must_subscribe_the_tick_and_be_matched():
    gate = lockstep_gate()
    half = complete_graph(subs={'encoder': ['/ctl'], '/clock': ['/traj']},
                          matched={'valve_command': 0})
    assert gate.missing(half) == ['controller: subscription on pressures, reference',
                                  'controller: valve_command publisher matched with ours']
    assert gate.missing(complete_graph()) == []


def test_the_fullest_publisher_is_named():
    # A probe publishing commands but subscribing nothing does not hide the controller.
    graph = complete_graph(pubs={'valve_command': ['/probe', '/ctl'], 'reference': ['/traj']})
    assert lockstep_gate().missing(graph) == []


def test_required_counts_are_named_with_what_is_there():
    graph = complete_graph(counts={'encoder': 1, 'pressures': 2, '/clock': 3})
    gate = StartGate(roles=LOCKSTEP_ROLES, required={'encoder': 2})
    assert gate.missing(graph) == ['encoder: 1 of 2 subscribers']


def test_the_gate_opens_after_the_graph_held_complete():
    gate = lockstep_gate()
    assert not gate.check(complete_graph(), 1.0)
    assert not gate.check(complete_graph(matched={'valve_command': 0}), 1.2)  # a break
    assert not gate.check(complete_graph(), 1.3)
    assert gate.check(complete_graph(), 1.8) and gate.opened
    assert gate.check(FakeGraph(), 2.0)  # open stays open


# ------------------------------------------------ real time (issue 12: every sample in the bag)
def test_real_time_waits_for_the_counts_without_clock():
    required = {'encoder': 2, 'pressures': 2, 'controller_status': 1, '/clock': 5}
    assert realtime_required(required) == {'encoder': 2, 'pressures': 2,
                                           'controller_status': 1}
    assert realtime_required({'/arm1/clock': 3, 'clock_drift': 1}) == {'clock_drift': 1}


def test_real_time_waits_for_the_counts_only():
    # The plant's real-time gate (vdc_ros_common.start.start_gate): counts, no roles.
    gate = StartGate(0.5, required=realtime_required({'encoder': 2, '/clock': 5}))
    assert gate.missing(FakeGraph(counts={'encoder': 2})) == []  # no trajectory, no /clock
    assert gate.missing(FakeGraph(counts={'encoder': 1})) == [
        'encoder: 1 of 2 subscribers']  # the recorder is not subscribed yet


def test_the_waiting_report_comes_once_a_second():
    gate = lockstep_gate()
    gate.check(FakeGraph(), 0.0)
    first = gate.waiting_report(0.0)
    assert first.startswith('waiting for: controller (valve_command publisher)')
    assert gate.waiting_report(0.5) is None
    assert gate.waiting_report(1.0) == first
    gate.check(complete_graph(), 1.1)  # nothing missing: the hold runs, nothing to say
    assert gate.waiting_report(5.0) is None


# ------------------------------------------------------------------------- re-send
def test_an_unanswered_tick_is_due_after_the_timeout_then_every_timeout():
    resend = Resend(1.0)
    assert not resend.due(100.0)  # nothing sent
    resend.sent(0.0)
    assert not resend.due(0.999)
    assert resend.due(1.0) and resend.count == 1
    assert not resend.due(1.5)
    assert resend.due(2.0) and resend.count == 2
    resend.answered()
    assert not resend.due(10.0)
    resend.sent(10.0)  # the next tick
    assert not resend.due(10.5)


@pytest.mark.parametrize('timeout', [0.0, -1.0, math.nan, math.inf])
def test_bad_resend_timeout_is_refused(timeout):
    with pytest.raises(ValueError, match='timeout'):
        Resend(timeout)
