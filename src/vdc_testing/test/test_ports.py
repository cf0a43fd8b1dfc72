"""The test and benchmark ports: outside the ephemeral range, one block per process."""

from pathlib import Path

import pytest

from vdc_testing import ports

RANGE = Path('/proc/sys/net/ipv4/ip_local_port_range')


def test_every_block_lies_below_the_ephemeral_range_of_this_machine():
    low = int(RANGE.read_text().split()[0]) if RANGE.exists() else 32768
    assert 1024 <= ports.BASE
    assert ports.BASE + ports.BLOCKS * ports.BLOCK <= low


def test_a_block_holds_its_offsets_and_refuses_others():
    first, last = ports.session_port(0), ports.session_port(ports.BLOCK - 1)
    assert last - first == ports.BLOCK - 1
    assert (first - ports.BASE) % ports.BLOCK == 0
    assert ports.session_pair(10) == (first + 10, first + 11)
    for offset in (-1, ports.BLOCK):
        with pytest.raises(ValueError, match='port offset'):
            ports.session_port(offset)
