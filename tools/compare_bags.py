"""Message-by-message comparison of two lock-step bags of the same run.

    .venv/bin/python tools/compare_bags.py OLD_BAG NEW_BAG

* ``encoder``, ``pressures``, ``reference``, ``valve_command`` and ``/clock``: the serialized
  messages must be byte-identical, in the same order.
* ``controller_status``: decoded with each bag's own message definition and compared value by
  value (exact float equality, NaN equal to NaN). An older bag has one field
  per VDC/PID term and a numeric ``law`` code; a newer one has ``term_names/term_values``. Old
  fields map to terms by name (``theta_b[i]`` -> ``theta_b_<i+1>``, ``estimates[i]`` ->
  ``estimate_<name>``); every finite old value must reappear, and every new term must have
  an old counterpart.
* ``/diagnostics`` carries wall-clock readings and is only counted.

Exit status 0 when the bags agree, 1 otherwise (the differences are printed).
"""

from __future__ import annotations

import math
import sys
from pathlib import Path
from typing import Any

from rosbags.highlevel import AnyReader

BYTE_TOPICS = ('encoder', 'pressures', 'reference', 'valve_command', 'clock')
COMMON = ('tick', 'faults', 'law_held', 'rejected_inputs', 'stale_events', 'reference_angle',
          'measured_angle', 'error', 'velocity_estimate', 'command_before_inverse', 'command',
          'saturated', 'period', 'jitter', 'latency')
OLD_LAWS = {0: 'pid', 1: 'vdc', 2: 'vdc_bsi', 3: 'vdc_adaptive'}
OLD_TERMS = ('required_velocity', 'required_acceleration', 'required_torque', 'required_force',
             'pressure_force', 'required_force_rate', 'flow_function', 'p_term', 'i_term',
             'd_term', 'backlash_offset')
ESTIMATES = ('inertia', 'gravity_moment', 'coulomb', 'viscous', 'inv_bulk_modulus', 'area_a',
             'area_b', 'c_p1', 'c_n1', 'c_p2', 'c_n2')


def read(path: Path) -> tuple[dict[str, list[bytes]], list[Any]]:
    """Raw messages per topic (last name component) and the decoded status messages."""
    raw: dict[str, list[bytes]] = {}
    status: list[Any] = []
    with AnyReader([path]) as reader:
        for conn, _, data in reader.messages():
            name = conn.topic.rstrip('/').rsplit('/', 1)[-1]
            raw.setdefault(name, []).append(bytes(data))
            if name == 'controller_status':
                status.append(reader.deserialize(data, conn.msgtype))
    return raw, status


def terms(msg: Any) -> tuple[str, dict[str, float]]:
    """(law name, {term: value}) of a status message of either format."""
    if hasattr(msg, 'term_names'):
        return msg.law, {n: float(v) for n, v in zip(msg.term_names, msg.term_values,
                                                     strict=True)}
    out = {name: float(getattr(msg, name)) for name in OLD_TERMS}
    out['valve_inverse_feasible'] = 1.0 if msg.valve_inverse_feasible else 0.0
    out.update({f'theta_b_{i + 1}': float(v) for i, v in enumerate(msg.theta_b)})
    out.update({f'estimate_{n}': float(v) for n, v in zip(ESTIMATES, msg.estimates,
                                                          strict=True)})
    return OLD_LAWS[msg.law], out


def same(a: float, b: float) -> bool:
    """Exact equality, NaN equal to NaN."""
    return (math.isnan(a) and math.isnan(b)) or a == b


def compare(old: Path, new: Path) -> list[str]:
    """Differences between the bags (empty when they agree)."""
    problems: list[str] = []
    old_raw, old_status = read(old)
    new_raw, new_status = read(new)
    for topic in BYTE_TOPICS:
        a, b = old_raw.get(topic, []), new_raw.get(topic, [])
        if len(a) != len(b):
            problems.append(f'{topic}: {len(a)} messages before, {len(b)} after')
        diff = sum(1 for x, y in zip(a, b, strict=False) if x != y)
        if diff:
            problems.append(f'{topic}: {diff} of {min(len(a), len(b))} messages differ')
        print(f'{topic:>18s}: {len(a)} / {len(b)} messages, {diff} differ (bytes)')
    if len(old_status) != len(new_status):
        problems.append(f'controller_status: {len(old_status)} before, {len(new_status)} after')
    values = 0
    for i, (a, b) in enumerate(zip(old_status, new_status, strict=False)):
        stamp_a = (a.header.stamp.sec, a.header.stamp.nanosec)
        stamp_b = (b.header.stamp.sec, b.header.stamp.nanosec)
        if stamp_a != stamp_b:
            problems.append(f'controller_status[{i}]: stamp {stamp_a} != {stamp_b}')
        for name in COMMON:
            x, y = float(getattr(a, name)), float(getattr(b, name))
            values += 1
            if not same(x, y):
                problems.append(f'controller_status[{i}].{name}: {x!r} != {y!r}')
        law_a, terms_a = terms(a)
        law_b, terms_b = terms(b)
        if law_a != law_b:
            problems.append(f'controller_status[{i}].law: {law_a} != {law_b}')
        for name, y in terms_b.items():
            values += 1
            if name not in terms_a:
                problems.append(f'controller_status[{i}]: new term {name} has no old field')
            elif not same(terms_a[name], y):
                problems.append(f'controller_status[{i}].{name}: {terms_a[name]!r} != {y!r}')
        lost = [n for n, x in terms_a.items() if n not in terms_b and not math.isnan(x)
                and not (n == 'valve_inverse_feasible' and law_a == 'pid')]
        if lost:
            problems.append(f'controller_status[{i}]: old values without a new term: {lost}')
        if len(problems) > 20:
            break
    print(f'{"controller_status":>18s}: {len(old_status)} / {len(new_status)} messages, '
          f'{values} values compared')
    print(f'{"diagnostics":>18s}: {len(old_raw.get("diagnostics", []))} / '
          f'{len(new_raw.get("diagnostics", []))} messages (wall clock: not compared)')
    return problems


def main(argv: list[str]) -> int:
    """Compare ``argv[1]`` (before) with ``argv[2]`` (after)."""
    if len(argv) != 3:
        print(__doc__.strip().splitlines()[2].strip(), file=sys.stderr)
        return 2
    problems = compare(Path(argv[1]), Path(argv[2]))
    for line in problems[:20]:
        print('DIFF', line)
    print('identical' if not problems else f'{len(problems)} differences')
    return 1 if problems else 0


if __name__ == '__main__':
    sys.exit(main(sys.argv))
