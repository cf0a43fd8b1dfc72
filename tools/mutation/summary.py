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
    print('| module | mutants | killed | survived | incompetent | pending |')
    print('|---|---|---|---|---|---|')
    survivors = []
    for session in sorted(out.glob('*.sqlite')):
        counts = {'killed': 0, 'survived': 0, 'incompetent': 0, 'pending': 0}
        for item, result in records(session):
            outcome = (result or {}).get('test_outcome') or 'pending'
            counts[outcome] = counts.get(outcome, 0) + 1
            if outcome == 'survived':
                for mutation in item['mutations']:
                    path = Path(mutation['module_path'])
                    line = mutation['start_pos'][0]
                    text = path.read_text().splitlines()[line - 1].strip() if path.exists() else ''
                    survivors.append((path.name, line, mutation['operator_name'], text))
        total = sum(counts.values())
        print(f'| {session.stem}.py | {total} | {counts["killed"]} | {counts["survived"]} | '
              f'{counts["incompetent"]} | {counts["pending"]} |')
    print()
    print('Survivors:')
    print()
    for name, line, operator, text in sorted(survivors):
        print(f'- `{name}:{line}` {operator.removeprefix("core/")}: `{text}`')
    return 0


if __name__ == '__main__':
    sys.exit(main(Path(sys.argv[1])))
