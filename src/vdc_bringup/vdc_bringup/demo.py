"""The main job: the thesis experiment on the node graph, recorded to bags, with a table.

For each law (by default every law of ``vdc_controller.registry``) it brings up the plant
simulator, trajectory generator, controller and recorder in lock-step simulated time, runs
the thesis sine for ``--duration`` seconds, shuts the graph down with
SIGINT (the bags are finalised) and then computes the comparison table from the recorded
bags, not from memory. Writes ``<out>/<law>/`` (rosbag2: metadata.yaml + .mcap),
``<out>/summary.json`` (the offline experiment's keys) and ``<out>/results.md``.

``--loop composed`` (the default) runs the plant, the trajectory and the controller in one
process (``vdc_bringup.composed``; with the recorder about 1.2x the rate of separate
processes: ``bench/bench_lockstep.py``),
``--loop separate`` each in its own, as ``ros2 run`` starts them; the recorder is always a
process of its own, and the bags of the two are byte-identical (``test_graph.py``).

``--target emulator`` runs the same experiment against the target emulator through the
hardware bridge (``vdc_hardware_bridge``: UDP, raw counts and ADC codes, lock-step), in
place of the simulator node; everything else, the bags included, is the same.

Ctrl-C stops the running law's graph (its bag is finalised), prints where the bags so far
are, complete and partial, and exits with 130, without a table.

Usage (inside the ROS environment, see ``make demo``)::

    python -m vdc_bringup.demo --duration 120 --out bags/thesis
    python -m vdc_bringup.demo --target emulator --duration 120 --out bags/thesis_bridge
"""

from __future__ import annotations

import argparse
import json
import signal
import sys
import time
from collections.abc import Callable, Sequence
from pathlib import Path

from vdc_bags import bagio
from vdc_bringup import graph
from vdc_controller import registry
from vdc_experiments.report import format_table, summarize


def report_progress(law: str) -> Callable[[str], None]:
    """Print the plant's progress lines as they appear in its log."""
    seen: set[str] = set()

    def report(log_text: str) -> None:
        for line in log_text.splitlines():
            if 'progress' in line and line not in seen:
                seen.add(line)
                print(f'  [{law:>12s}] {line.split("]: ", 1)[-1]}', file=sys.stderr,
                      flush=True)

    return report


def run_law(law: str, duration: float, out: Path, min_rtf: float = 0.2,
            target: str = 'sim', composed: bool = True) -> Path:
    """Run one law through the graph; return its bag directory.

    ``target``: ``sim`` (the simulator node) or ``emulator`` (bridge + target emulator).
    ``composed``: with the simulator, plant, trajectory and controller in one process.
    """
    bag = out / law
    started = time.monotonic()
    if target == 'emulator':
        g = graph.start_bridge(law, duration, out / 'logs' / law, bag)
        driver = 'emulator'
    else:
        g = graph.start_lockstep(law, duration, out / 'logs' / law, bag, composed=composed)
        driver = 'plant'
    try:
        # Ends with the run, or at once with the node that failed (graph.exit_decision).
        code = g.supervise(driver, timeout=30.0 + duration / min_rtf,
                           progress=report_progress(law))
        if driver == 'emulator':
            time.sleep(0.5)  # the last samples reach the recorder
    finally:
        codes = g.stop()
    if code != 0:
        raise graph.GraphError(f'{driver} exited with {code}:\n' + g.tail(driver))
    bad = {name: c for name, c in codes.items() if c not in (0, None)}
    if bad:
        raise graph.GraphError(f'nodes exited with errors {bad}:\n'
                               + '\n'.join(g.tail(n) for n in bad))
    wall = time.monotonic() - started
    print(f'  [{law:>12s}] {duration:g} s simulated in {wall:.1f} s wall '
          f'(graph start and shutdown included)', file=sys.stderr, flush=True)
    return bag


def summarize_bags(out: Path, laws: Sequence[str]) -> dict[str, dict[str, object]]:
    """Summary entries computed from the bags in ``out``."""
    summary: dict[str, dict[str, object]] = {}
    for law in laws:
        log = bagio.read_run(out / law)
        entry = summarize(log)
        entry['law'] = law
        entry['bag'] = str(out / law)
        entry['messages'] = bagio.topic_counts(out / law)
        summary[law] = entry
    return summary


#: Exit code after Ctrl-C (128 + SIGINT), as a shell reports an interrupted command.
INTERRUPTED = 128 + signal.SIGINT


def interrupted_report(out: Path, laws: Sequence[str], done: Sequence[str]) -> str:
    """What an interrupted demo leaves: the complete bags, the partial one, no table."""
    lines = [f'interrupted: no table; the bags so far are in {out}/']
    for law in laws:
        bag = out / law
        if law in done:
            lines.append(f'  {bag}  complete')
        elif bag.exists():
            lines.append(f'  {bag}  partial (cut short; readable: make analyze BAGS={bag})')
    return '\n'.join(lines)


def main(argv: Sequence[str] | None = None) -> int:
    """Command-line entry point."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--duration', type=float, default=120.0,
                        help='simulated seconds per law (thesis: 120)')
    parser.add_argument('--out', type=Path, default=None,
                        help='output directory (default bags/<date-time>)')
    parser.add_argument('--laws', default=','.join(registry.names()),
                        help='comma-separated laws (default: every registered law)')
    parser.add_argument('--target', choices=('sim', 'emulator'), default='sim',
                        help='simulator node, or the target emulator through the bridge')
    parser.add_argument('--loop', choices=('composed', 'separate'), default='composed',
                        help='with the simulator: plant, trajectory and controller in one '
                        'process (composed) or one process each (separate)')
    args = parser.parse_args(argv)
    if not args.duration > 0.0:
        parser.error('--duration must be > 0')
    laws = [law for law in args.laws.split(',') if law]
    unknown = sorted(set(laws) - set(registry.names()))
    if unknown:
        parser.error(f'--laws: unknown {unknown}; choose from {registry.names()}')
    out = args.out or Path(time.strftime('bags/%Y%m%d-%H%M%S'))
    if any((out / law).exists() for law in laws):
        parser.error(f'{out} already holds bags for these laws; choose another --out')
    out.mkdir(parents=True, exist_ok=True)
    done: list[str] = []
    try:
        for law in laws:
            print(f'running {law} ...', file=sys.stderr, flush=True)
            run_law(law, args.duration, out, target=args.target,
                    composed=args.loop == 'composed')
            done.append(law)
    except KeyboardInterrupt:
        # Ctrl-C: run_law's graph.stop() has finalised the running law's bag.
        signal.signal(signal.SIGINT, signal.SIG_IGN)  # a second Ctrl-C: let this finish
        print(interrupted_report(out, laws, done), file=sys.stderr, flush=True)
        return INTERRUPTED
    summary = summarize_bags(out, laws)
    (out / 'summary.json').write_text(json.dumps(summary, indent=2) + '\n')
    table = format_table(summary)
    (out / 'results.md').write_text(table + '\n')
    print(table)
    print(f'\nbags and summary.json in {out} (computed from the recorded bags)')
    return 0


if __name__ == '__main__':
    sys.exit(main())
