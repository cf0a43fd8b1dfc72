"""Isolate each test session's DDS traffic: its own domain, localhost only.

Two checkouts testing at once (or a demo running beside the tests) would otherwise see each
other's topics. The node processes the tests start inherit this environment.
"""

import os

os.environ.setdefault('ROS_DOMAIN_ID', str(1 + os.getpid() % 100))
os.environ.setdefault('ROS_AUTOMATIC_DISCOVERY_RANGE', 'LOCALHOST')
