"""Fault injection on the real nodes over real DDS (``vdc_testing.faults``).

Each group starts the installed node executables as processes, injects its faults through
a probe node in this process and returns one row per fault; every row must pass. The
table of all rows is printed at the end of the session (conftest.py).
"""

import os

import pytest

if not os.environ.get('CI'):
    pytest.importorskip('rclpy', reason='needs ROS 2: run through make test')

from vdc_testing import faults  # noqa: E402

pytestmark = pytest.mark.ros


@pytest.mark.parametrize('group', list(faults.GROUPS))
def test_fault_group(group, tmp_path, fault_rows):
    rows = faults.GROUPS[group](tmp_path)
    fault_rows.extend(rows)
    failed = [f'{r.fault}: {r.reaction} ({r.detail})' for r in rows if not r.passed]
    assert not failed, '\n'.join(failed)


def test_at_least_fifteen_distinct_faults(fault_rows):
    groups = {r.node for r in fault_rows}
    if len(groups) < 4:
        pytest.skip('needs the fault groups to have run in this session')
    assert len({r.fault for r in fault_rows}) >= 15, [r.fault for r in fault_rows]
