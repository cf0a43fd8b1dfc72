"""ROS 2 node: publishes the reference (vdc_interfaces/Reference) from a profile.

Lock-step (``mode: lockstep``, with ``use_sim_time``): on each /clock tick k it publishes
the references up to tick k + ``lookahead``, each evaluated at exactly t = i T (as the
offline loop does) and stamped i T. The lookahead (default 1) saves the controller a hop of
waiting; ``duration`` (set to the plant's) stops it at the run's last tick, so a run records
exactly one reference per tick.
Real-time: a wall-clock timer publishes the reference for the current time.

Run: ``ros2 run trajectory_gen trajectory_gen --ros-args --params-file config/trajectory.yaml``
"""

from __future__ import annotations

import dataclasses
from typing import Any

from rclpy.node import Node
from rosgraph_msgs.msg import Clock

from trajectory_gen.profiles import PROFILES, Profile, make_profile
from vdc_interfaces.msg import Reference
from vdc_ros_common import topics
from vdc_ros_common.node_main import run_node
from vdc_ros_common.params import ParameterError, declare_tree
from vdc_ros_common.timeutil import NS_PER_S, period_ns, to_ns, to_time

NODE_DEFAULTS: dict[str, Any] = {
    'profile': 'sine',
    'mode': 'lockstep',
    'control_period': 0.001,
    'lookahead': 1,
    'duration': 0.0,
}
DESCRIPTIONS = {
    'profile': f'profile kind: {" | ".join(PROFILES)}',
    'mode': 'lockstep (driven by /clock) | realtime (wall-clock timer)',
    'control_period': 'reference sample period T [s]',
    'lookahead': 'lock-step: references published ahead of the clock [ticks]',
    'duration': 'lock-step: no reference at or after this time, 0 = unbounded [s]',
}


def profile_defaults() -> dict[str, Any]:
    """Every profile's fields as ``<kind>.<field>`` defaults."""
    out: dict[str, Any] = {}
    for kind, cls in PROFILES.items():
        for f in dataclasses.fields(cls):
            value = getattr(cls(), f.name)
            out[f'{kind}.{f.name}'] = list(value) if isinstance(value, tuple) else value
    return out


class TrajectoryNode(Node):
    """Reference publisher."""

    def __init__(self) -> None:
        super().__init__('trajectory_gen')
        values = declare_tree(self, {**NODE_DEFAULTS, **profile_defaults()}, DESCRIPTIONS)
        kind = str(values['profile'])
        if kind not in PROFILES:
            raise ParameterError(f'profile = {kind!r}: must be one of {sorted(PROFILES)}')
        prefix = f'{kind}.'
        fields = {k[len(prefix):]: (tuple(v) if isinstance(v, list) else v)
                  for k, v in values.items() if k.startswith(prefix)}
        self.profile: Profile = make_profile(kind, **fields)
        self.period = float(values['control_period'])
        if not 0.0 < self.period <= 0.1:
            raise ParameterError(f'control_period = {self.period}: must lie in (0, 0.1] s')
        self.lookahead = int(values['lookahead'])
        if self.lookahead < 0:
            raise ParameterError(f'lookahead = {self.lookahead}: must be >= 0')
        self.mode = str(values['mode'])
        duration = float(values['duration'])
        if duration < 0.0:
            raise ParameterError(f'duration = {duration}: must be >= 0')
        self.period_ns = period_ns(self.period)
        self.last_tick = int(round(duration / self.period)) - 1 if duration > 0.0 else None
        self.next_tick = 0
        self.pub = self.create_publisher(Reference, topics.REFERENCE, topics.DATA_QOS)
        if self.mode == 'lockstep':
            self.create_subscription(Clock, '/clock', self.on_clock, topics.DATA_QOS)
        elif self.mode == 'realtime':
            self.create_timer(self.period, self.on_timer)
        else:
            raise ParameterError(f'mode = {self.mode!r}: must be lockstep or realtime')
        self.get_logger().info(f'{kind} reference, {self.mode}')

    def publish(self, t: float, stamp_ns: int) -> None:
        """Publish the profile at time ``t`` [s] with the given stamp."""
        theta, omega, alpha = self.profile(t)
        msg = Reference(angle=theta, velocity=omega, acceleration=alpha)
        msg.header.stamp = to_time(stamp_ns)
        self.pub.publish(msg)

    def on_clock(self, msg: Clock) -> None:
        """Publish every reference up to the clock's tick plus the lookahead."""
        tick = int(round(to_ns(msg.clock) / self.period_ns))
        last = tick + self.lookahead
        if self.last_tick is not None:
            last = min(last, self.last_tick)
        while self.next_tick <= last:
            k = self.next_tick
            self.publish(k * self.period, k * self.period_ns)
            self.next_tick += 1

    def on_timer(self) -> None:
        """Real-time: the reference for now."""
        now_ns = self.get_clock().now().nanoseconds
        if self.next_tick == 0:
            self.start_ns = now_ns
        self.next_tick += 1
        self.publish((now_ns - self.start_ns) / NS_PER_S, now_ns)


def main(args: list[str] | None = None) -> int:
    """Entry point of ``ros2 run trajectory_gen trajectory_gen``."""
    return run_node(TrajectoryNode, args)


if __name__ == '__main__':
    raise SystemExit(main())
