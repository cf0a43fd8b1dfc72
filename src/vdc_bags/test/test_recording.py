"""Recording bookkeeping and bag recovery, on synthetic bags (no ROS needed)."""

import struct

import numpy as np
import pytest

from vdc_bags import bagio, recover, synthetic
from vdc_bags.recording import (
    RecordingError,
    TopicStats,
    cdr_stamp,
    format_report,
    late_start_text,
    parse_rates,
    rate_for,
    report_mapping,
)
from vdc_common.runlog import RunLog


def cdr(stamp_ns: int, payload: bytes = b'\x00' * 16) -> bytes:
    sec, nsec = divmod(stamp_ns, 1_000_000_000)
    return b'\x00\x01\x00\x00' + struct.pack('<iI', sec, nsec) + payload


def test_stamp_is_read_from_the_cdr_header():
    assert cdr_stamp(cdr(12_345_678_901)) == 12_345_678_901
    big = b'\x00\x00\x00\x00' + struct.pack('>iI', 3, 7)
    assert cdr_stamp(big) == 3_000_000_007
    with pytest.raises(ValueError):
        cdr_stamp(b'\x00\x01\x00\x00\x01')


def test_expected_missing_gaps_and_repeats():
    stats = TopicStats(rate=1000.0)
    stamps = [k * 1_000_000 for k in range(1000) if not 300 <= k < 350]  # 50 lost
    for s in stamps:
        stats.add(cdr(s))
    stats.add(cdr(stamps[-1], b'\x01' * 16))  # the same stamp, other content
    stats.add(cdr(stamps[10]))  # a late one, long after
    assert stats.expected == 1000
    assert stats.received == 952 and stats.repeated == 2
    assert stats.missing == 50
    assert stats.gaps == 1
    table = format_report({'/encoder': stats, '/diagnostics': TopicStats()})
    assert '| /encoder | 1000 | 952 | 0 | 1000 | 50 | 1 | 2 | 0 |' in table
    assert '| /diagnostics | - | 0 | 0 | - | - | - | - | - |' in table


def test_a_re_sent_tick_is_counted_once_and_not_written():
    """The plant re-sends tick 1 (the same bytes), and the trajectory its lookahead."""
    stats = TopicStats(rate=1000.0, start=0)
    sent = [cdr(k * 1_000_000) for k in range(3)]
    kept = [stats.add(m) for m in sent + [sent[1], sent[2]] + [cdr(3_000_000)]]
    assert kept == [True, True, True, False, False, True]
    assert (stats.received, stats.resent, stats.repeated, stats.missing) == (6, 2, 0, 0)
    assert report_mapping({'/reference': stats})['/reference']['resent'] == 2
    # Byte-identical only: the same stamp with other content is a repeat, and is kept.
    assert stats.add(cdr(3_000_000, b'\x02' * 16)) and stats.repeated == 1
    # Topics without a rate (diagnostics, latched data) are never filtered.
    other = TopicStats()
    assert other.add(sent[0]) and other.add(sent[0]) and other.resent == 0


def test_counts_start_at_the_run_start_not_at_the_first_message():
    # A recorder that joined 1.22 s into a 1 kHz run (issue 13): 1220 messages never seen.
    stats = TopicStats(rate=1000.0, start=0)
    for k in range(1220, 2000):
        stats.add(cdr(k * 1_000_000))
    assert stats.expected == 2000 and stats.received == 780
    assert stats.missing == 1220 and stats.missing_at_start == 1220
    assert late_start_text('/encoder', stats) == (
        '/encoder: recording began 1.220 s after the run started: its first 1220 messages '
        'are missing from the bag')
    row = report_mapping({'/encoder': stats})['/encoder']
    assert row['missing'] == 1220 and row['missing_at_start'] == 1220 and row['run_start'] == 0
    assert format_report({'/encoder': stats}).splitlines()[-1].endswith('| 1220 |')


def test_a_recording_from_the_run_start_misses_nothing():
    stats = TopicStats(rate=1000.0, start=0)
    for k in range(2000):
        stats.add(cdr(k * 1_000_000))
    assert (stats.expected, stats.missing, stats.missing_at_start) == (2000, 0, 0)
    assert late_start_text('/encoder', stats) is None


def test_without_a_run_start_the_count_starts_at_the_first_message():
    # No plant announced the run (a probe's stream): as before, from the first stamp.
    stats = TopicStats(rate=1000.0)
    for k in range(500, 1000):
        stats.add(cdr(k * 1_000_000))
    assert (stats.expected, stats.missing, stats.missing_at_start) == (500, 0, 0)


def test_a_run_start_learnt_late_applies_to_what_was_counted():
    stats = TopicStats(rate=1000.0)
    for k in range(300, 400):
        stats.add(cdr(10**9 + k * 1_000_000))
    stats.start = 10**9  # run_start arrived after the first messages (real-time stamps)
    assert stats.expected == 400 and stats.missing_at_start == 300
    # A message stamped before the announced start counts from itself.
    stats.add(cdr(10**9 - 5_000_000))
    assert stats.origin == 10**9 - 5_000_000 and stats.expected == 405


def test_topics_without_a_rate_expect_nothing():
    stats = TopicStats(start=0)
    stats.add(cdr(5 * 10**9))
    assert stats.expected is None and stats.missing_at_start is None
    assert late_start_text('/diagnostics', stats) is None


def test_rates_parse_and_match_namespaced_topics():
    rates = parse_rates(['/clock=1000', 'encoder=500'])
    assert rate_for('/clock', rates) == 1000.0
    assert rate_for('/rig1/encoder', rates) == 500.0
    assert rate_for('/pressures', rates) is None
    for bad in ('encoder', 'encoder=0', 'encoder=fast', '=5'):
        with pytest.raises(RecordingError, match='expected_rates'):
            parse_rates([bad])


def small_log(n: int = 6000) -> RunLog:
    t = np.arange(n) * 1e-3
    keys = ('theta_d', 'omega_d', 'theta', 'u', 'u_d', 'saturated', 'theta_b1', 'theta_b2',
            'theta_b3', 'p_a', 'p_b', 'p_s', 'omega_est')
    return RunLog.from_mapping({'t': t, **{k: np.sin(t + i) for i, k in enumerate(keys)}})


def test_recover_rebuilds_a_killed_bag(tmp_path, capsys):
    bag = synthetic.write_run(small_log(), tmp_path / 'run')
    complete = bagio.topic_counts(bag)
    # What a SIGKILL leaves: no metadata.yaml, the file cut in the middle of its data.
    (bag / 'metadata.yaml').unlink()
    mcap = next(bag.glob('*.mcap'))
    data = mcap.read_bytes()
    mcap.write_bytes(data[:int(len(data) * 0.6)])
    result = recover.recover(bag)
    assert bagio.has_metadata(bag)
    assert (bag / 'run.mcap.damaged').exists()
    counts = bagio.topic_counts(bag)
    assert counts == result.counts
    # Whole chunks before the cut survive, nothing after it; every topic in step.
    assert 0 < counts['/encoder'] < complete['/encoder']
    assert set(counts) == set(complete)
    log = bagio.read_run(bag)
    assert np.allclose(log.theta, np.sin(np.arange(len(log)) * 1e-3 + 2))
    assert recover.main([str(bag)]) == 0  # complete now: nothing to do
    assert 'bag is complete' in capsys.readouterr().out


def test_recover_refuses_an_empty_directory(tmp_path):
    (tmp_path / 'empty').mkdir()
    assert recover.main([str(tmp_path / 'empty')]) == 1
