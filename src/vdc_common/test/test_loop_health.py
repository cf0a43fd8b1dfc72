"""The ticks of a real-time loop: due, missed, answered, and the report once behind."""

import pytest

from vdc_common.loop_health import ANSWER_GOAL, LoopHealth

T = 0.001


def run(health: LoopHealth, ticks: int, answer: bool, start: int = 0) -> None:
    """``ticks`` ticks at period T, each answered or not."""
    for k in range(start, start + ticks):
        health.interval(T)
        health.sample_sent(k)
        if answer:
            assert health.command(k)


def test_every_tick_answered_meets_the_goal():
    health = LoopHealth(T)
    assert health.window(0.0) is None  # the first call starts the window
    run(health, 1000, True)
    window = health.window(1.0)
    assert window is not None and window.met
    assert (window.due, window.answered, window.missed) == (1000, 1000, 0)
    assert health.unanswered == 0


def test_only_the_newest_samples_command_answers_it_and_only_once():
    health = LoopHealth(T)
    health.sample_sent(1)
    health.sample_sent(2)
    assert not health.command(1)  # too late: sample 2 went out
    assert health.command(2) and not health.command(2)
    assert health.answered == 1 and health.unanswered == 1


def test_an_interval_of_n_periods_is_n_minus_1_missed():
    health = LoopHealth(T)
    health.interval(T)
    health.interval(1.4 * T)
    health.interval(3.0 * T)
    assert health.missed == 2


def test_a_silent_controller_is_reported_within_a_few_ticks():
    health = LoopHealth(T)
    health.window(0.0)
    run(health, 500, True)
    allowed = round((1 - ANSWER_GOAL) / T)  # 1 % of a window's ticks
    reports = []
    for k in range(500, 600):
        health.sample_sent(k)
        behind = health.check(0.5 + (k - 500) * T)
        if behind is not None:
            reports.append((k, behind))
    assert len(reports) == 1  # once per window
    k, behind = reports[0]
    # Sample k went out while k - 500 earlier ones were left unanswered.
    assert k - 500 == allowed + 1 and not behind.met
    assert 'loop behind' in behind.text()
    window = health.window(1.0)
    assert window is not None and not window.met
    run(health, 1000, True, start=600)
    assert health.check(2.0) is None  # a new window, on time again
    assert health.window(2.0).met


@pytest.mark.parametrize('period', [0.0, -1.0])
def test_the_period_must_be_positive(period):
    with pytest.raises(ValueError, match='period'):
        LoopHealth(period)
