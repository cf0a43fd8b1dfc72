"""Isolate each test session's DDS traffic: its own domain, localhost only.

Two checkouts testing at once (or a demo running beside the tests) would otherwise see each
other's topics. The node processes the tests start inherit this environment.

Localhost by the suite's loopback profile (config/fastdds_localhost.xml), not by
``ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST``: under that range rmw_fastrtps adds a
shared-memory transport whatever the profile says, and a publisher whose subscriber was
SIGKILLed then blocked for seconds (config/fastdds.xml). ``SUBNET`` is Jazzy's default
range; the whitelist keeps it on loopback.
"""

import os
from pathlib import Path

import pytest

CONFIG = Path(__file__).resolve().parent / 'config'
os.environ.setdefault('ROS_DOMAIN_ID', str(1 + os.getpid() % 100))
os.environ['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'SUBNET'
os.environ['FASTRTPS_DEFAULT_PROFILES_FILE'] = str(CONFIG / 'fastdds_localhost.xml')

CORE_ONLY = os.environ.get('VDC_CORE_ONLY') == '1'


def pytest_ignore_collect(collection_path: Path, config: pytest.Config) -> bool | None:
    """``make test-core`` (VDC_CORE_ONLY=1): skip ``ros``-marked modules before importing them.

    Those modules import the built workspace (vdc_interfaces) at module level, which a
    checkout set up with ``make setup`` alone does not have.
    """
    if CORE_ONLY and collection_path.suffix == '.py' and collection_path.name.startswith('test_'):
        return 'pytestmark = pytest.mark.ros' in collection_path.read_text()
    return None
