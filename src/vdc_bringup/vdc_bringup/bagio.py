"""Read a recorded run back from its rosbag2 directory (no ROS needed: rosbags only).

``read_run`` rebuilds, per control tick, the signals the metrics need from
``/controller_status`` (which carries reference, measurement, command and estimates) and
``/pressures``, and returns them under the names the offline experiment logs use.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import numpy as np
from rosbags.highlevel import AnyReader

STATUS = 'controller_status'
PRESSURES = 'pressures'


def _stamp_ns(msg: Any) -> int:
    return int(msg.header.stamp.sec) * 1_000_000_000 + int(msg.header.stamp.nanosec)


def topic_messages(path: Path | str, suffix: str) -> list[tuple[int, Any]]:
    """(log time [ns], message) of every message on the topic ending in ``suffix``."""
    out: list[tuple[int, Any]] = []
    with AnyReader([Path(path)]) as reader:
        conns = [c for c in reader.connections if c.topic.rstrip('/').endswith(suffix)]
        for conn, timestamp, raw in reader.messages(connections=conns):
            out.append((timestamp, reader.deserialize(raw, conn.msgtype)))
    return out


def topic_counts(path: Path | str) -> dict[str, int]:
    """Number of messages per topic."""
    with AnyReader([Path(path)]) as reader:
        return {c.topic: c.msgcount for c in reader.connections}


def raw_messages(path: Path | str) -> dict[str, list[bytes]]:
    """Serialized messages per topic, in recorded order (for message-by-message checks)."""
    out: dict[str, list[bytes]] = {}
    with AnyReader([Path(path)]) as reader:
        for conn, _, raw in reader.messages():
            out.setdefault(conn.topic, []).append(bytes(raw))
    return out


def read_run(path: Path | str) -> dict[str, np.ndarray]:
    """Per-tick arrays of a recorded run, ordered by stamp.

    Keys: t, theta_d, theta, error, u, u_d, saturated, theta_b1..3, omega_est, p_a, p_b,
    p_s, latency, period (SI units).
    """
    status = sorted((_stamp_ns(m), m) for _, m in topic_messages(path, STATUS))
    if not status:
        raise ValueError(f'{path}: no {STATUS} messages')
    pressures = {_stamp_ns(m): m for _, m in topic_messages(path, PRESSURES)}
    n = len(status)
    log = {key: np.zeros(n) for key in (
        't', 'theta_d', 'theta', 'error', 'u', 'u_d', 'saturated', 'theta_b1', 'theta_b2',
        'theta_b3', 'omega_est', 'p_a', 'p_b', 'p_s', 'latency', 'period')}
    for i, (stamp, m) in enumerate(status):
        log['t'][i] = stamp * 1e-9
        log['theta_d'][i] = m.reference_angle
        log['theta'][i] = m.measured_angle
        log['error'][i] = m.error
        log['u'][i] = m.command
        log['u_d'][i] = m.command_before_inverse
        log['saturated'][i] = 1.0 if m.saturated else 0.0
        for j in range(3):
            log[f'theta_b{j + 1}'][i] = m.theta_b[j]
        log['omega_est'][i] = m.velocity_estimate
        log['latency'][i] = m.latency
        log['period'][i] = m.period
        p = pressures.get(stamp)
        log['p_a'][i] = p.chamber_a if p is not None else math.nan
        log['p_b'][i] = p.chamber_b if p is not None else math.nan
        log['p_s'][i] = p.supply if p is not None else math.nan
    return log
