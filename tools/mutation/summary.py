"""Summarise cosmic-ray sessions (tools/mutation.sh): counts and every survivor's line.

Usage: python tools/mutation/summary.py results/mutation > results/mutation/summary.md
"""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path


def records(session: Path) -> list[tuple[dict, dict | None]]:
    """(work item, result) of every mutant of a session (``cosmic-ray dump``)."""
    binary = Path(sys.executable).parent / 'cosmic-ray'
    dump = subprocess.run([str(binary), 'dump', str(session)], capture_output=True, text=True,
                          check=True).stdout
    return [tuple(json.loads(line)) for line in dump.splitlines() if line.strip()]


def main(out: Path) -> int:
    """Print the markdown summary of every ``*.sqlite`` session in ``out``."""
    print('| module | mutants run | killed | survived | incompetent | pending | filtered out |')
    print('|---|---|---|---|---|---|---|')
    survivors = []
    for session in sorted(out.glob('*.sqlite')):
        counts = {'killed': 0, 'survived': 0, 'incompetent': 0, 'pending': 0, 'skipped': 0}
        for item, result in records(session):
            if (result or {}).get('worker_outcome') == 'skipped':  # not a sign or gain
                counts['skipped'] += 1
                continue
            outcome = (result or {}).get('test_outcome') or 'pending'
            counts[outcome] = counts.get(outcome, 0) + 1
            if outcome == 'survived':
                source = out / f'{session.stem}.source.py'  # the module as mutated
                lines = source.read_text().splitlines() if source.exists() else []
                for mutation in item['mutations']:
                    line = mutation['start_pos'][0]
                    text = lines[line - 1].strip() if line <= len(lines) else ''
                    survivors.append((f'{session.stem}.py', line, mutation['operator_name'],
                                      text))
        total = sum(counts.values()) - counts['skipped']
        print(f'| {session.stem}.py | {total} | {counts["killed"]} | {counts["survived"]} | '
              f'{counts["incompetent"]} | {counts["pending"]} | {counts["skipped"]} |')
    print()
    print('Survivors:')
    print()
    for name, line, operator, text in sorted(survivors):
        print(f'- `{name}:{line}` {operator.removeprefix("core/")}: `{text}`')
    return 0


if __name__ == '__main__':
    sys.exit(main(Path(sys.argv[1])))
