"""The real-time loop through the hardware bridge and the target emulator, idle and loaded.

The bridge's goal: 0 dead-man events and at most 0.5 % late samples under the
background load. Each row is a 20 s real-time run of ``vdc_bsi`` through
``vdc_bringup.graph.start_bridge`` (controller, trajectory, bridge, emulator; no recorder),
side by side in one run: idle, then under ``vdc_testing.load``; at normal priority, then
as on a rig (``start_bridge(realtime=True)``): every node as ``config/realtime.yaml`` sets
it (the loop's two ends, bridge and controller, at SCHED_FIFO 50 with gc.freeze, mlockall
and the CPU latency limit) and the emulator at SCHED_FIFO ``graph.TARGET_PRIORITY``: on a
rig the target is a board of its own, which the PC's load does not slow down. The figures are the
bridge's last ``bridge_status`` (dead-man events, samples accepted, dropped as late, lost)
and the emulator's own summary line (periods, commands applied, its dead-man events). The
bridge's dead-man count leaves out the event at the run's end (the emulator stops, so do
the controller's commands).
"""

import re
import sys
import tempfile
import time
from pathlib import Path

from vdc_bringup import graph
from vdc_interfaces.msg import BridgeStatus
from vdc_testing.load import BackgroundLoad
from vdc_testing.ports import session_pair
from vdc_testing.probe_node import Probe

DURATION = 20.0
PORTS = session_pair(122)


def measure(tmp: Path, rig: bool) -> dict[str, float]:
    """One run: the bridge's counters after ``DURATION`` s and the emulator's summary."""
    probe = Probe(watch=())
    status: list[BridgeStatus] = []
    probe.node.create_subscription(BridgeStatus, 'bridge_status', status.append, 10)
    g = graph.start_bridge('vdc_bsi', DURATION, tmp / 'logs', None, mode='realtime',
                           ports=PORTS, realtime=rig)
    try:
        g.wait('emulator', timeout=DURATION + 60.0)
        time.sleep(0.5)
    finally:
        g.stop()
        probe.close()
    if not status:
        raise RuntimeError('no bridge_status received:\n' + g.tail('bridge'))
    last = status[-1]
    # The emulator's run ends, the controller gets no more samples and stops commanding,
    # and the bridge's dead-man engages once more: that last event is the run's end. The
    # dead-man count is the one of the last status taken while samples still flowed.
    flowing = [m for m in status if m.samples_accepted < last.samples_accepted]
    during = flowing[-1] if flowing else last
    done = re.findall(r'done: (\d+) periods.*commands applied (\d+).*dead-man events (\d+)',
                      g.logs['emulator'].read_text())
    periods, applied, target_deadman = (int(x) for x in done[-1]) if done else (0, 0, -1)
    return {'deadman': float(during.deadman_events), 'accepted': float(last.samples_accepted),
            'late': float(last.late), 'lost': float(last.lost), 'periods': float(periods),
            'applied': float(applied), 'target_deadman': float(target_deadman)}


def main() -> int:
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        for rig in (False, True):
            rows.append(('idle', rig, measure(Path(tmp) / f'idle{rig}', rig)))
        with BackgroundLoad(duration=2 * DURATION + 150.0) as load:
            for rig in (False, True):
                rows.append(('load', rig, measure(Path(tmp) / f'load{rig}', rig)))
    print(f'bridge + emulator, vdc_bsi, real time, {DURATION:g} s; load = {load.describe()}')
    print('  where  priorities  dead-man  samples accepted  late (share)   lost  emulator: '
          'periods  commands applied  its dead-man  goal')
    for where, rig, r in rows:
        share = r['late'] / max(1.0, r['accepted'] + r['late'])
        met = r['deadman'] == 0 and share <= 0.005
        label = 'rig FIFO' if rig else 'normal'
        print(f"  {where:5s}  {label:10s}  {r['deadman']:8.0f}  {r['accepted']:16.0f}  "
              f"{r['late']:5.0f} "
              f"({share * 100:5.2f} %)  {r['lost']:5.0f}  {r['periods']:17.0f} "
              f"{r['applied']:16.0f}  {r['target_deadman']:12.0f}  {'met' if met else 'NOT'}")
    return 0


if __name__ == '__main__':
    sys.exit(main())
