"""``make demo`` interrupted with Ctrl-C: where the partial bags are, exit 130, no traceback."""

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

if not os.environ.get('CI'):
    pytest.importorskip('rclpy', reason='needs ROS 2: run through make test')

from vdc_bags import bagio  # noqa: E402

pytestmark = pytest.mark.ros


def test_ctrl_c_during_a_law_says_where_the_partial_bags_are_and_exits_130(tmp_path):
    out = tmp_path / 'demo'
    log = tmp_path / 'demo.log'
    with log.open('wb') as handle:
        # A terminal's Ctrl-C goes to the whole foreground process group: the demo and the
        # graph it started. The demo gets a group of its own here, and the group gets it.
        demo = subprocess.Popen(
            [sys.executable, '-m', 'vdc_bringup.demo', '--duration', '20', '--laws',
             'pid,vdc', '--out', str(out)],
            stdout=handle, stderr=subprocess.STDOUT, start_new_session=True)
    try:
        deadline = time.monotonic() + 240.0
        # The law has started: the plant logged its first progress line (10 % of the run).
        plant_log = out / 'logs' / 'pid' / 'plant.log'
        while not (plant_log.exists() and 'progress 10 %' in plant_log.read_text(
                errors='replace')):
            assert demo.poll() is None, log.read_text()
            assert time.monotonic() < deadline, log.read_text()
            time.sleep(0.2)
        os.killpg(demo.pid, signal.SIGINT)
        code = demo.wait(timeout=120.0)
    finally:
        if demo.poll() is None:
            os.killpg(demo.pid, signal.SIGKILL)
            demo.wait()
    text = log.read_text(errors='replace')
    assert code == 130, text
    assert 'Traceback' not in text, text
    assert f'the bags so far are in {out}/' in text, text
    assert f'{out / "pid"}  partial' in text, text
    assert str(out / 'vdc') not in text.split('interrupted:')[1], text  # never started
    # The partial bag is a valid bag: the recorder finalised it on the Ctrl-C.
    assert bagio.has_metadata(out / 'pid')
    assert bagio.topic_counts(out / 'pid').get('/encoder', 0) > 0
    assert not (out / 'summary.json').exists()
    assert not Path(out / 'results.md').exists()
