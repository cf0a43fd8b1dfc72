"""The fault table of the fault-injection groups run in this session."""

import pytest

FAULT_ROWS: list = []


@pytest.fixture(scope='session')
def fault_rows():
    """Rows of the fault-injection groups run in this session (printed at the end)."""
    return FAULT_ROWS


def pytest_terminal_summary(terminalreporter):
    """Print the fault table when the fault-injection tests ran."""
    if FAULT_ROWS:
        from vdc_testing.faults import format_details, format_table

        terminalreporter.write_sep('=', 'fault injection')
        terminalreporter.write_line(format_table(FAULT_ROWS))
        terminalreporter.write_line(format_details(FAULT_ROWS))
