"""Lock-step real-time factor of the full node graph at a 1 ms control period.

Goal (issue 3): >= 1.0 with recording on this 2-core machine. Runs the graph (plant,
trajectory, controller with vdc_bsi) with and without the recorder in the same run, and
reports each process's CPU share, which is what limits the rate.
"""

import re
import sys
import tempfile
import time
from pathlib import Path

from vdc_bringup import graph

DURATION = 10.0


def cpu_seconds(pid: int) -> float:
    fields = Path(f'/proc/{pid}/stat').read_text().split()
    return (int(fields[13]) + int(fields[14])) / 100.0


def run(record: bool, tmp: Path) -> tuple[float, dict[str, float]]:
    bag = tmp / 'bag' if record else None
    logs = tmp / ('logs_rec' if record else 'logs_norec')
    g = graph.start_lockstep('vdc_bsi', DURATION, logs, bag)
    plant_log = logs / 'plant.log'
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
    g.stop()
    stamps = [float(s) for s in re.findall(
        r'\[(\d+\.\d+)\] \[hydraulic_plant_sim\]: (?:graph ready|run complete)',
        plant_log.read_text())]
    cpu = {name: (end[name] - start[name]) / window for name in end}
    return DURATION / (stamps[1] - stamps[0]), cpu


def main() -> int:
    with tempfile.TemporaryDirectory() as tmp:
        rtf_rec, cpu_rec = run(True, Path(tmp))
        rtf_plain, _ = run(False, Path(tmp))
    print(f'lock-step graph, vdc_bsi, T = 1 ms, {DURATION:g} s simulated, 2 cores')
    print(f'  with recorder:    RTF {rtf_rec:5.2f}  (goal 1.0: '
          f'{"met" if rtf_rec >= 1.0 else "NOT met"}, ratio {rtf_rec:.2f})')
    print(f'  without recorder: RTF {rtf_plain:5.2f}  (recording costs '
          f'{100 * (1 - rtf_rec / rtf_plain):.0f} %)')
    total = sum(cpu_rec.values())
    print('  CPU per process with recorder (share of one core, 3 s inside the run):')
    for name, share in sorted(cpu_rec.items()):
        print(f'    {name:>10s}: {100 * share:5.1f} %')
    print(f'    {"total":>10s}: {100 * total:5.1f} % of 200 %')
    return 0


if __name__ == '__main__':
    sys.exit(main())
