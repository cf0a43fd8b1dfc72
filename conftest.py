"""Isolate each test session's DDS traffic: its own domain, localhost only.

Two checkouts testing at once (or a demo running beside the tests) would otherwise see each
other's topics. The node processes the tests start inherit this environment.
"""

import os
from pathlib import Path

import pytest

os.environ.setdefault('ROS_DOMAIN_ID', str(1 + os.getpid() % 100))
os.environ.setdefault('ROS_AUTOMATIC_DISCOVERY_RANGE', 'LOCALHOST')

CORE_ONLY = os.environ.get('VDC_CORE_ONLY') == '1'


def pytest_ignore_collect(collection_path: Path, config: pytest.Config) -> bool | None:
    """``make test-core`` (VDC_CORE_ONLY=1): skip ``ros``-marked modules before importing them.

    Those modules import the built workspace (vdc_interfaces) at module level, which a
    checkout set up with ``make setup`` alone does not have.
    """
    if CORE_ONLY and collection_path.suffix == '.py' and collection_path.name.startswith('test_'):
        return 'pytestmark = pytest.mark.ros' in collection_path.read_text()
    return None
