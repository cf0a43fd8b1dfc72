"""The target emulator's real-time loop: its overrun rule (no ROS)."""

import socket
import time

import numpy as np
import pytest
from hypothesis import assume, given
from hypothesis import strategies as st

from hydraulic_plant_sim import HydraulicPlant
from vdc_hardware_bridge.calibration import Calibration
from vdc_hardware_bridge.emulator import Emulator, next_deadline, plant_params
from vdc_hardware_bridge.protocol import Sample, decode

T = 1e-3


def test_a_period_on_time_or_less_than_one_period_late_runs_as_due():
    assert next_deadline(5, 10.0 + 5 * T - 1e-4, 10.0, T) == (5, 0)
    assert next_deadline(5, 10.0 + 5 * T + 0.9 * T, 10.0, T) == (5, 0)


@given(k=st.integers(0, 10**6), late=st.floats(0.0, 500.0))
def test_an_overrun_skips_the_whole_periods_it_missed(k, late):
    """Period k is ``late`` periods overdue: the m = floor(late) before now are missed."""
    assume(abs(late - round(late)) > 1e-6)  # clear of the boundaries, for the float grid
    start = 3.0
    now = start + (k + late) * T
    nxt, missed = next_deadline(k, now, start, T)
    assert missed == int(late)
    assert nxt == k + missed
    assert start + nxt * T <= now < start + (nxt + 1) * T  # due, and the next one is not


def emulator(plant: HydraulicPlant) -> tuple[Emulator, socket.socket]:
    rx = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    rx.bind(('127.0.0.1', 0))
    rx.settimeout(0.0)
    emu = Emulator(rx.getsockname(), 0, plant, Calibration(), period=T)
    return emu, rx


class StallingPlant(HydraulicPlant):
    """The plant model, with one advance that takes ``stall`` seconds (a preempted board)."""

    stall = 0.05
    calls = 0

    def advance(self, u: float, dt: float) -> None:
        self.calls += 1
        if self.calls == 20:
            time.sleep(self.stall)
        super().advance(u, dt)


def test_an_overrun_is_counted_and_not_sent_as_a_burst_of_samples():
    """A 50 ms stall: about 50 periods missed, and the samples after it 1 kHz again.

    Catching the missed periods up would send about 50 samples back to back (gaps of
    microseconds), each stamped up to 50 ms late.
    """
    params, theta0 = plant_params(None)
    p = StallingPlant(params, theta0=theta0, period=T)
    emu, rx = emulator(p)
    with rx, emu.sock:
        emu.run_realtime(0.2)
        stamps = []
        while True:
            try:
                data = rx.recv(256)
            except BlockingIOError:
                break
            msg = decode(data)
            assert isinstance(msg, Sample)
            stamps.append(msg.header.time_us * 1e-6)
    assert emu.stats.periods_missed >= 45
    gaps = np.diff(stamps)
    assert gaps.max() >= StallingPlant.stall
    # One short gap follows the overrun (the missed period's successor runs at once); the
    # rest are the scheduler's. A catch-up would give about 50.
    assert (gaps < 0.3 * T).sum() <= 5, np.sort(gaps)[:10]
    assert len(stamps) == emu.seq == pytest.approx(200 - emu.stats.periods_missed, abs=3)
