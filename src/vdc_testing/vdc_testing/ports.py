"""UDP ports for the tests and benchmarks: below Linux's ephemeral range, a block per process.

Linux hands out source ports of unbound sockets from ``net.ipv4.ip_local_port_range``
(32768-60999 by default). A test port in that range can already be another socket's: a
bridge test under the background load failed with 'Address already in use' on 44504. The
ports here are below it, in a block of ``BLOCK`` ports chosen by the
process id, so that two test sessions on one host rarely share one.
"""

from __future__ import annotations

import os

#: The first port of the first block; the last block ends below 32768 [-].
BASE = 20000
#: Ports per process [-].
BLOCK = 128
#: Blocks: BASE + BLOCKS * BLOCK = 31 520 [-].
BLOCKS = 90


def session_port(offset: int) -> int:
    """Port ``offset`` (0..BLOCK-1) of this process's block.

    Raises:
        ValueError: for an offset outside the block.
    """
    if not 0 <= offset < BLOCK:
        raise ValueError(f'port offset {offset}: must be in 0..{BLOCK - 1}')
    return BASE + (os.getpid() % BLOCKS) * BLOCK + offset


def session_pair(offset: int) -> tuple[int, int]:
    """Ports ``offset`` and ``offset + 1`` of this process's block (bridge, target)."""
    return session_port(offset), session_port(offset + 1)
