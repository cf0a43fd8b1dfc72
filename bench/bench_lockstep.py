"""Lock-step real-time factor of the full node graph at a 1 ms control period.

Goals: RTF >= 1.0 with recording and >= 2.0 without, on this 2-core machine.
Runs the graph (plant, trajectory, controller with vdc_bsi) with and without the recorder,
with each executor of ``vdc_common.realtime.EXECUTORS`` (``realtime.executor`` on every
node), and with the loop composed in one process (``vdc_bringup.composed``: plant,
trajectory and controller in one LeanExecutor, the ``plant`` column), there without and
with intra-process delivery (``realtime.intra_process``: the messages between the three
nodes as direct calls while nothing else subscribes to them), side by side in one run, and
reports each process's CPU per simulated tick, which is what limits the rate.
"""

import re
import sys
import tempfile
import time
from pathlib import Path

from vdc_bringup import graph
from vdc_common.realtime import EXECUTORS

DURATION = 10.0
#: The composed rows run longer: at RTF 4 a 10 s run ends inside the CPU window.
COMPOSED_DURATION = 30.0


def cpu_seconds(pid: int) -> float:
    fields = Path(f'/proc/{pid}/stat').read_text().split()
    return (int(fields[13]) + int(fields[14])) / 100.0


def run(record: bool, executor: str, tmp: Path, composed: bool = False,
        intra_process: bool = True) -> tuple[float, dict[str, float]]:
    """One lock-step run: (RTF, CPU seconds per simulated second of each process)."""
    label = (f'{executor}_{"rec" if record else "norec"}{"_composed" if composed else ""}'
             f'{"" if intra_process else "_dds"}')
    bag = tmp / f'bag_{label}' if record else None
    logs = tmp / f'logs_{label}'
    duration = COMPOSED_DURATION if composed else DURATION
    g = graph.start_lockstep('vdc_bsi', duration, logs, bag,
                             node_params={'realtime.executor': executor,
                                          'realtime.intra_process': intra_process},
                             composed=composed)
    plant_log = logs / 'plant.log'
    try:  # a node that fails must not leave the others running into the next row
        deadline = time.monotonic() + 60
        while 'graph ready' not in plant_log.read_text() and time.monotonic() < deadline:
            time.sleep(0.1)
        time.sleep(1.0)
        start = {name: cpu_seconds(p.pid) for name, p in g.processes.items()}
        t0 = time.monotonic()
        time.sleep(3.0)  # a window inside the run: CPU shares of the steady lock-step loop
        end = {name: cpu_seconds(p.pid) for name, p in g.processes.items()}
        window = time.monotonic() - t0
        g.wait('plant', timeout=600)
    finally:
        g.stop()
    stamps = [float(s) for s in re.findall(
        r'\[(\d+\.\d+)\] \[hydraulic_plant_sim\]: (?:graph ready|run complete)',
        plant_log.read_text())]
    rtf = duration / (stamps[1] - stamps[0])
    # CPU per simulated second = CPU share of one core / RTF (1 ms of CPU per tick = 1.0).
    cpu = {name: (end[name] - start[name]) / window / rtf for name in end}
    return rtf, cpu


def main() -> int:
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        for executor in EXECUTORS:
            for record in (True, False):
                rtf, cpu = run(record, executor, Path(tmp))
                rows.append((executor, record, rtf, cpu))
        for record in (True, False):
            for intra_process in (False, True):
                rtf, cpu = run(record, 'lean', Path(tmp), composed=True,
                               intra_process=intra_process)
                rows.append(('composed' if intra_process else 'comp/dds', record, rtf, cpu))
    print(f'lock-step graph, vdc_bsi, T = 1 ms, {DURATION:g} s simulated '
          f'({COMPOSED_DURATION:g} s composed), 2 cores; comp/dds: composed, '
          'realtime.intra_process false')
    print('  CPU per tick [ms] of each process (3 s inside the run)')
    names = ['plant', 'controller', 'trajectory', 'recorder']
    print(f'  {"executor":>8s} {"recorder":>8s} {"RTF":>5s}  goal  '
          + ' '.join(f'{n:>10s}' for n in names) + f' {"total":>6s}')
    base: dict[bool, float] = {}
    for executor, record, rtf, cpu in rows:
        goal = 1.0 if record else 2.0
        base.setdefault(record, rtf)
        cells = ' '.join(f'{cpu[n]:10.2f}' if n in cpu else f'{"-":>10s}' for n in names)
        print(f'  {executor:>8s} {"on" if record else "off":>8s} {rtf:5.2f}  '
              f'{"met" if rtf >= goal else "NOT":>4s}  {cells} {sum(cpu.values()):6.2f}'
              f'   (x{rtf / base[record]:.2f} of {EXECUTORS[0]})')
    return 0


if __name__ == '__main__':
    sys.exit(main())
