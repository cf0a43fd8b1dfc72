"""rig_priority: every thread of the process at SCHED_FIFO in the block, set back after."""

import os
import threading

import pytest

from vdc_common import realtime
from vdc_testing.rig_priority import HARNESS_PRIORITY, rig_priority


def policy(tid: int) -> tuple[int, int]:
    return os.sched_getscheduler(tid), os.sched_getparam(tid).sched_priority


@pytest.mark.skipif(os.geteuid() != 0, reason='SCHED_FIFO needs root or CAP_SYS_NICE')
def test_threads_run_at_fifo_in_the_block_and_normal_after():
    stop = threading.Event()
    old = threading.Thread(target=stop.wait, daemon=True)
    old.start()
    seen: dict[str, tuple[int, int]] = {}
    try:
        with rig_priority() as applied:
            new = threading.Thread(
                target=lambda: seen.update(new=policy(threading.get_native_id())) or stop.wait(),
                daemon=True)
            new.start()
            while 'new' not in seen:
                stop.wait(0.001)
            inside = {tid: policy(tid) for tid in realtime.threads()}
        after = {tid: policy(tid) for tid in realtime.threads()}
    finally:
        stop.set()
    assert applied
    assert seen['new'] == (os.SCHED_FIFO, HARNESS_PRIORITY)  # started inside: inherits it
    assert set(inside.values()) == {(os.SCHED_FIFO, HARNESS_PRIORITY)}
    assert old.native_id in inside and new.native_id in inside
    assert set(after.values()) == {(os.SCHED_OTHER, 0)}
