"""What the graph reports on its diagnostics topic, over real processes and DDS.

A healthy lock-step run is OK throughout, stamped with the simulated time of the bag; two
graphs in two namespaces each keep their reports in their own namespace and bag.
"""

import os
from pathlib import Path

import pytest

if not os.environ.get('CI'):
    pytest.importorskip('rclpy', reason='needs ROS 2: run through make test')

from vdc_bags import bagio  # noqa: E402
from vdc_bringup import graph  # noqa: E402

pytestmark = pytest.mark.ros
DURATION = 3.0
TICKS = int(DURATION / 1e-3)
PLANT = '/hydraulic_plant_sim'


def level(status: object) -> int:
    """A DiagnosticStatus level as a number (a byte: bytes or int, by reader)."""
    value = status.level  # type: ignore[attr-defined]
    return value[0] if isinstance(value, bytes) else int(value)


def statuses(bag: Path, topic: str) -> list[tuple[int, object]]:
    """(array stamp [ns], DiagnosticStatus) of every status recorded on ``topic``."""
    out = []
    for _, array in bagio.topic_messages(bag, topic):
        for status in array.status:
            out.append((bagio.stamp_ns(array), status))
    return out


def run(tmp: Path, namespaces: tuple[str, ...]) -> dict[str, Path]:
    """One lock-step graph per namespace, at once, each recorded; their bags."""
    graphs = {ns: graph.start_lockstep('vdc_bsi', DURATION, tmp / f'logs{ns.strip("/")}',
                                       tmp / (ns.strip('/') or 'root'), namespace=ns)
              for ns in namespaces}
    try:
        for g in graphs.values():
            assert g.supervise('plant', timeout=240.0) == 0, g.tail('plant')
    finally:
        codes = {ns: g.stop() for ns, g in graphs.items()}
    for ns, g in graphs.items():
        assert all(c == 0 for c in codes[ns].values()), (ns, codes[ns], g.tail('plant'))
        log = g.logs['plant'].read_text(errors='replace')
        assert f'run complete: {TICKS} ticks' in log, log
    return {ns: tmp / (ns.strip('/') or 'root') for ns in namespaces}


def test_a_healthy_lock_step_run_reports_ok_stamped_with_simulated_time(tmp_path):
    bag = run(tmp_path, ('',))['']
    plant = [(t, s) for t, s in statuses(bag, '/diagnostics') if s.name == PLANT]
    assert plant, bagio.topic_counts(bag)
    # No dead-man in lock-step (each tick waits for its command): not one WARN or ERROR.
    assert [s.message for _, s in plant if level(s) != 0] == []
    values = {kv.key: kv.value for kv in plant[-1][1].values}
    assert values['dead-man events [-]'] == '0' and values['rejected commands [-]'] == '0'
    # The stamps are the plant's simulated time, the time of the bag's /clock and samples:
    # within the run, never decreasing, and moving while it runs.
    stamps = [t for t, _ in plant]
    assert all(0 <= t <= TICKS * 1_000_000 for t in stamps), stamps
    assert stamps == sorted(stamps)
    running = [t for t, s in plant if s.message == 'running']
    assert running and max(running) > 0, [(t, s.message) for t, s in plant]


def test_each_namespaced_graph_keeps_its_diagnostics_in_its_own_bag(tmp_path):
    bags = run(tmp_path, ('/arm1', '/arm2'))
    for ns, bag in bags.items():
        counts = bagio.topic_counts(bag)
        assert '/diagnostics' not in counts, counts
        assert counts.get(f'{ns}/diagnostics', 0) > 0, counts
        names = {s.name for _, s in statuses(bag, f'{ns}/diagnostics')}
        # Every node of this graph reports, and only those.
        assert f'{ns}{PLANT}' in names and f'{ns}/vdc_controller' in names, names
        assert all(name.startswith(f'{ns}/') for name in names), names
