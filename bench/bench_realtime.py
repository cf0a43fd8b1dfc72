"""Real-time mode: control period, latency, dead-man events and bag completeness, lever by lever.

The plant's 1 kHz timer holds the last command; the controller reacts to each encoder
sample; the recorder records every topic. Each row is a
20 s run of ``vdc_bsi`` through ``vdc_bringup.graph.start_realtime``, side by side in one
run: idle and under the background load of ``vdc_testing.load`` (a busy loop per core and
a memory stream, normal priority), adding one lever per row:

1. rclpy's SingleThreadedExecutor at normal priority (the suite's first real-time graph);
2. its EventsExecutor (``realtime.executor: events``) for every node;
3. the suite's LeanExecutor (``lean``, the default) for every node;
4. the loop (plant, controller) at SCHED_FIFO 50, the others at normal priority;
5. the loop also with ``realtime.gc_freeze`` and ``realtime.lock_memory``;
6. every node by its role (``config/realtime.yaml``, the launch file's ``realtime:=true``:
   loop at SCHED_FIFO 50 with 5's settings, trajectory and recorder at nice -10), first
   without the file's two wakeup levers (``realtime.cpu_latency: -1``, and the plant
   sleeping to its 1 kHz timer: ``realtime.spin_margin: 0``), then with the CPU latency
   limit of 0 (idle CPUs poll), then also the plant polls its wait set (zero-timeout
   waits) for the last ``spin_margin`` before each tick, both loop processes on any CPU;
7. rows 1 to 6 run on ``config/fastdds.xml`` without its writer entry (Fast DDS's 3 s
   heartbeat, the profile the suite had first); then the profile as it is (every
   writer's heartbeat every 100 ms);
8. then ``config/realtime.yaml`` as it is: also the loop's two ends on a CPU each (plant on
   0, controller on 1, ``realtime.cpu_affinity``).

Before the graph's rows, idle and under the load: **the platform's floor**, a thread at
SCHED_FIFO 99 that only sleeps to 1 ms deadlines (``vdc_testing.sleeper``, what cyclictest
measures), no ROS and nothing else; then the same thread as the plant runs, with the CPUs'
wakeup latency limited to 0 and a busy wait for the last 0.3 ms before each deadline. Its
period is what the machine itself delivers; a loop cannot beat it.

Rows 4 to 8 use the LeanExecutor.

``--rig`` runs only the acceptance's rows: the two floors and the rig configuration (row
8), idle and under the load, for ``--duration`` s (60 s: the real-time goal's length).

Figures from the bag: the period and the latency of the controller's status over the
steady part (after 2 s), the plant's dead-man events (its last /diagnostics summary), and
how many of the plant's ticks the bag holds on /encoder, and how many of those the law ran
on (a /controller_status with the sample's stamp). The goal: period p50 1.000 ms +- 1 %,
p99 <= 1.2 ms, max <= 3 ms, latency p99 <= 0.5 ms, 0 dead-man events, every sample in the
bag. Needs root or CAP_SYS_NICE for rows 4-6.
"""

import argparse
import json
import os
import re
import subprocess
import sys
import tempfile
import xml.etree.ElementTree as ET
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from vdc_bags import bagio
from vdc_bringup import graph
from vdc_experiments import config
from vdc_testing.load import BackgroundLoad

DURATION = 20.0
PRIORITY = 50


@dataclass(frozen=True)
class Lever:
    """One row: its label and what it sets."""

    label: str
    node_params: dict[str, object] = field(default_factory=dict)
    loop_params: dict[str, object] = field(default_factory=dict)
    realtime: bool = False
    floor: bool = False  # the platform's floor: the sleeper alone, no graph
    floor_spin: float = 0.0  # [s] the sleeper busy-waits this long before each deadline
    floor_latency: int = -1  # [us] the sleeper holds /dev/cpu_dma_latency at this
    plant_params: dict[str, object] = field(default_factory=dict)
    default_heartbeat: bool = True  # the profile without its writer entry (Fast DDS's 3 s)


SINGLE = Lever('SingleThreadedExecutor', {'realtime.executor': 'single'})
EVENTS = Lever('EventsExecutor', {'realtime.executor': 'events'})
LEAN = Lever('LeanExecutor', {'realtime.executor': 'lean'})
LOOP_FIFO = Lever(f'+ loop at SCHED_FIFO {PRIORITY}', {'realtime.executor': 'lean'},
                  loop_params={'realtime.priority': PRIORITY})
LOOP_FREEZE = Lever('+ loop gc.freeze and mlockall', {'realtime.executor': 'lean'},
                    loop_params={'realtime.priority': PRIORITY, 'realtime.gc_freeze': True,
                                 'realtime.lock_memory': True})
UNPINNED = {'realtime.cpu_affinity': ''}  # config/realtime.yaml's but on any CPU
ROLE_BASE = Lever('+ every node by role, no wakeup levers', {'realtime.executor': 'lean'},
                  loop_params={'realtime.cpu_latency': -1, **UNPINNED}, realtime=True,
                  plant_params={'realtime.spin_margin': 0.0, **UNPINNED})
ROLE_QOS = Lever('+ CPU latency limit 0 (idle CPUs poll)', {'realtime.executor': 'lean'},
                 loop_params=UNPINNED, realtime=True,
                 plant_params={'realtime.spin_margin': 0.0, **UNPINNED})
ROLE_SPIN = Lever('+ plant spins to its tick', {'realtime.executor': 'lean'},
                  loop_params=UNPINNED, realtime=True, plant_params=UNPINNED)
HEARTBEAT = Lever('+ writer heartbeat 100 ms (config/fastdds.xml)',
                  {'realtime.executor': 'lean'}, loop_params=UNPINNED, realtime=True,
                  plant_params=UNPINNED, default_heartbeat=False)
ALL_FIFO = Lever('+ loop pinned, a CPU each (config/realtime.yaml)',
                 {'realtime.executor': 'lean'}, realtime=True, default_heartbeat=False)
FLOOR = Lever('platform floor: SCHED_FIFO 99 sleeper alone', floor=True)
FLOOR_RIG = Lever('floor, as the plant: CPU latency 0, spin 0.3 ms', floor=True,
                  floor_spin=3e-4, floor_latency=0)
ROWS = [('idle', FLOOR), ('idle', FLOOR_RIG), ('idle', SINGLE), ('idle', LEAN),
        ('idle', ROLE_BASE), ('idle', ROLE_SPIN), ('idle', HEARTBEAT), ('idle', ALL_FIFO),
        ('load', FLOOR), ('load', FLOOR_RIG), ('load', SINGLE), ('load', EVENTS),
        ('load', LEAN), ('load', LOOP_FIFO), ('load', LOOP_FREEZE), ('load', ROLE_BASE),
        ('load', ROLE_QOS), ('load', ROLE_SPIN), ('load', HEARTBEAT), ('load', ALL_FIFO)]
#: ``--rig``: the acceptance's rows only.
RIG_ROWS = [(where, lever) for where in ('idle', 'load') for lever in (FLOOR, FLOOR_RIG, ALL_FIFO)]


def default_heartbeat_profile(out: Path) -> Path:
    """``config/fastdds.xml`` without its default data_writer entry, written to ``out``.

    The writers then have Fast DDS's own timing (a heartbeat every 3 s), as the suite's
    profile had first; everything else (UDP only, 4 MiB buffers) is
    the same.
    """
    ns = 'http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles'
    ET.register_namespace('', ns)
    tree = ET.parse(config.CONFIG_DIR / 'fastdds.xml')
    profiles = tree.getroot().find(f'{{{ns}}}profiles')
    for writer in profiles.findall(f'{{{ns}}}data_writer'):
        profiles.remove(writer)
    tree.write(out, encoding='UTF-8', xml_declaration=True)
    return out


def deadman_events(bag: Path) -> int:
    """The plant's dead-man count in its last /diagnostics summary."""
    events = 0
    for _, msg in bagio.topic_messages(bag, '/diagnostics'):
        for status in msg.status:
            if 'hydraulic_plant_sim' not in status.name:
                continue
            for kv in status.values:
                if kv.key == 'dead-man events [-]':
                    events = int(kv.value)
    return events


def measure_floor(lever: Lever, duration: float = DURATION) -> dict[str, float]:
    """``vdc_testing.sleeper`` for ``duration`` s at SCHED_FIFO 99, in its own process."""
    out = subprocess.run([sys.executable, '-m', 'vdc_testing.sleeper', '--seconds',
                          str(duration), '--priority', '99', '--spin', str(lever.floor_spin),
                          '--cpu-latency', str(lever.floor_latency)], capture_output=True,
                         text=True, timeout=duration + 60, check=True).stdout
    r = json.loads(out)
    nan = float('nan')
    return {'period_p50': r['period_p50'], 'period_p99': r['period_p99'],
            'period_max': r['period_max'], 'latency_p99': r['late_p99'], 'deadman': nan,
            'ticks': nan, 'encoder': nan, 'status': nan}


def measure(tmp: Path, lever: Lever, duration: float = DURATION) -> dict[str, float]:
    """One row: ``lever``'s graph (or floor) for ``duration`` s; its figures."""
    if lever.floor:
        return measure_floor(lever, duration)
    bag = tmp / 'rec'
    profile = os.environ.get('FASTRTPS_DEFAULT_PROFILES_FILE')
    if lever.default_heartbeat:
        tmp.mkdir(parents=True, exist_ok=True)
        os.environ['FASTRTPS_DEFAULT_PROFILES_FILE'] = str(
            default_heartbeat_profile(tmp / 'fastdds_default_heartbeat.xml'))
    try:
        g = graph.start_realtime('vdc_bsi', duration, tmp / 'logs', bag,
                                 node_params=lever.node_params, loop_params=lever.loop_params,
                                 realtime=lever.realtime, plant_params=lever.plant_params)
    finally:
        if profile is None:
            os.environ.pop('FASTRTPS_DEFAULT_PROFILES_FILE', None)
        else:
            os.environ['FASTRTPS_DEFAULT_PROFILES_FILE'] = profile
    try:  # a plant that fails must not leave the other nodes running into the next row
        g.wait('plant', timeout=duration + 60)
        done = re.findall(r'run complete: (\d+) ticks', g.logs['plant'].read_text())
    finally:
        g.stop()
    if not done:
        raise RuntimeError(f'{lever.label}: the plant did not complete its run:\n'
                           f'{g.tail("plant")}')
    ticks = int(done[-1])
    log = bagio.read_run(bag)
    keep = log['t'] > log['t'][0] + 2.0
    period = log['period'][keep]
    period = period[np.isfinite(period)]
    latency = log['latency'][keep]
    # Per tick: the plant's samples in the bag, and those the law ran on (a status with the
    # sample's stamp; the statuses the controller publishes while it holds 0 V, before and
    # after the run, carry the time of the hold and do not count).
    samples = {bagio.stamp_ns(m) for _, m in bagio.topic_messages(bag, '/encoder')}
    answered = samples & {bagio.stamp_ns(m)
                          for _, m in bagio.topic_messages(bag, '/controller_status')}
    return {
        'period_p50': float(np.percentile(period, 50)),
        'period_p99': float(np.percentile(period, 99)),
        'period_max': float(np.max(period)),
        'latency_p99': float(np.percentile(latency, 99)),
        'deadman': float(deadman_events(bag)),
        'ticks': float(ticks),
        'encoder': float(len(samples)),
        'status': float(len(answered)),
    }


def meets(r: dict[str, float]) -> bool:
    """The real-time goal."""
    return (abs(r['period_p50'] - 1e-3) <= 1e-5 and r['period_p99'] <= 1.2e-3
            and r['period_max'] <= 3e-3 and r['latency_p99'] <= 0.5e-3 and r['deadman'] == 0
            and r['encoder'] == r['ticks'] and r['status'] == r['ticks'])


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--duration', type=float, default=DURATION,
                        help='seconds per row (default %(default)g)')
    parser.add_argument('--rig', action='store_true',
                        help='only the floors and the rig configuration, idle and loaded')
    args = parser.parse_args(argv)
    rows = RIG_ROWS if args.rig else ROWS
    results = []
    with tempfile.TemporaryDirectory() as tmp:
        load = BackgroundLoad(duration=len(rows) * (args.duration + 40.0))
        for i, (where, lever) in enumerate(rows):
            if where == 'load' and not load.processes:
                load.start()
            results.append((where, lever, measure(Path(tmp) / str(i), lever, args.duration)))
        load.stop()
    print(f'real-time graph, vdc_bsi, 1 kHz plant timer, {args.duration:g} s, recorder on; '
          f'load = {load.describe()}')
    print('  where  lever                                         period p50/p99/max [ms]'
          '  lat p99  dead-man  ticks  in bag: encoder answered  goal')
    for where, lever, r in results:
        goal = 'floor' if lever.floor else 'met' if meets(r) else 'NOT'
        print(f"  {where:5s}  {lever.label:44s}  {r['period_p50'] * 1e3:5.3f} "
              f"{r['period_p99'] * 1e3:6.3f} {r['period_max'] * 1e3:6.2f}    "
              f"{r['latency_p99'] * 1e3:5.3f}  {r['deadman']:8.0f}  {r['ticks']:5.0f}"
              f"  {r['encoder']:15.0f} {r['status']:6.0f}  {goal}")
    print('  (floor: the period between the sleeper\'s wakeups; "lat p99" is its wakeup minus '
          'deadline)')
    return 0


if __name__ == '__main__':
    sys.exit(main())
