"""Isolate each test session's DDS traffic: its own domain, localhost only.

Two checkouts testing at once (or a demo running beside the tests) would otherwise see each
other's topics. The node processes the tests start inherit this environment.
"""

import os

os.environ.setdefault('ROS_DOMAIN_ID', str(1 + os.getpid() % 100))
os.environ.setdefault('ROS_AUTOMATIC_DISCOVERY_RANGE', 'LOCALHOST')


import pytest  # noqa: E402

FAULT_ROWS: list = []


@pytest.fixture(scope='session')
def fault_rows():
    """Rows of the fault-injection groups run in this session (printed at the end)."""
    return FAULT_ROWS


def pytest_terminal_summary(terminalreporter):
    """Print the fault table when the fault-injection tests ran."""
    if FAULT_ROWS:
        from vdc_bringup.faults import format_details, format_table

        terminalreporter.write_sep('=', 'fault injection')
        terminalreporter.write_line(format_table(FAULT_ROWS))
        terminalreporter.write_line(format_details(FAULT_ROWS))
