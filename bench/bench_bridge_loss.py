"""The real-time loop through the bridge under packet loss: how closely it still tracks.

``test_bridge.py``'s packet-loss test asserts that the loop survives the loss (the loss
counted, every command within the valve's range, the arm in its stroke, the controller
answering to the end); the figures of how well it does so depend on the host and are
printed here. Each row is a real-time run of ``vdc_bsi`` through
``vdc_bringup.graph.start_bridge`` as on a rig (``realtime=True``), recorded, with the
target emulator dropping ``loss`` of the datagrams each way: the bridge's counters, the
controller's period and latency (p50, max) from the bag, and the largest tracking error
after the first 3 s of the recorded statuses (nan if they span less). Run it on the host
in question, e.g. under ``tools/slowhost --``.
"""

import argparse
import math
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from vdc_bags import bagio
from vdc_bringup import graph
from vdc_testing.ports import session_pair

PORTS = session_pair(124)


def measure(tmp: Path, loss: float, duration: float) -> dict[str, float]:
    """One recorded run at ``loss``; its figures."""
    bag = tmp / 'bag'
    g = graph.start_bridge('vdc_bsi', duration, tmp / 'logs', bag, mode='realtime',
                           loss=loss, ports=PORTS, realtime=True)
    try:
        g.wait('emulator', timeout=duration + graph.RUN_TIMEOUT)
        time.sleep(0.5)  # the recorder takes what is still on its way
    finally:
        g.stop()
    last = max((m for _, m in bagio.topic_messages(bag, 'bridge_status')),
               key=lambda m: m.samples_accepted)
    log = bagio.read_run(bag)
    tracking = log['t'] > log['t'][0] + 3.0
    period = log['period'][np.isfinite(log['period'])]
    return {'accepted': float(last.samples_accepted), 'late': float(last.late),
            'lost': float(last.lost), 'deadman': float(last.deadman_events),
            'period_p50': float(np.median(period)), 'period_max': float(np.max(period)),
            'latency_p50': float(np.median(log['latency'])),
            'latency_max': float(np.max(log['latency'])),
            'error_max': float(np.degrees(np.nanmax(np.abs(log['error'][tracking]))))
            if tracking.any() else math.nan}


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--duration', type=float, default=6.0, help='seconds per run')
    parser.add_argument('--loss', type=float, nargs='+', default=[0.0, 0.01, 0.10],
                        help='datagram loss of each run [-]')
    args = parser.parse_args(argv)
    print(f'bridge + emulator as on a rig, vdc_bsi, real time, {args.duration:g} s a run')
    print('   loss  accepted   late   lost  dead-man  period p50/max [ms]  '
          'latency p50/max [ms]  max |e| after 3 s [deg]')
    for loss in args.loss:
        with tempfile.TemporaryDirectory() as tmp:
            r = measure(Path(tmp), loss, args.duration)
        print(f"  {loss:5.0%}  {r['accepted']:8.0f}  {r['late']:5.0f}  {r['lost']:5.0f}  "
              f"{r['deadman']:8.0f}  {r['period_p50'] * 1e3:8.3f} / {r['period_max'] * 1e3:7.1f}"
              f"  {r['latency_p50'] * 1e3:9.3f} / {r['latency_max'] * 1e3:7.1f}  "
              f"{r['error_max']:14.2f}")
    return 0


if __name__ == '__main__':
    sys.exit(main())
