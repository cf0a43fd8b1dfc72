"""ROS 2 node: publishes the reference (vdc_interfaces/Reference) from a profile.

Modes (``mode`` and ``control_period`` T, shared by every node: ``config/common.yaml``,
declared through ``vdc_ros_common.params.declare_common``).
Lock-step (``mode: lockstep``, with ``use_sim_time``): on each /clock tick k it publishes
the references up to tick k + ``lookahead``, each evaluated at exactly t = i T (as the
offline loop does) and stamped i T. The lookahead (default 1) saves the controller a hop of
waiting; ``duration`` (set to the plant's) stops it at the run's last tick, so a run records
exactly one reference per tick. A repeated /clock (the plant re-sends an unanswered tick,
``vdc_common.start_gate.Resend``) publishes the same references of that tick again.
Real-time: a wall-clock timer publishes the reference for the current time, while a node
subscribes to ``reference`` (checked every ``SUBSCRIBER_CHECK``): with nobody to feed the
node sleeps instead of publishing 1000 messages a second.

Limits (``limits.*``, ``trajectory_gen.limits``): at start-up the profile is sampled over
``duration`` (or ``check_horizon`` when unbounded) and refused, with its peak, if it leaves
the angle, velocity or acceleration limits. Every published sample also passes a clip;
a clipped sample carries its ``LIMITED_*`` bits and is counted, logged and reported on
``/diagnostics``. The profile and the limits may change at run time (``ros2 param set``):
the candidate goes through the same validation and scan, or is refused.

Run: ``ros2 run trajectory_gen trajectory_gen --ros-args --params-file config/trajectory.yaml
--params-file config/common.yaml`` (common.yaml after the node's file, so that ``-p``
overrides win: ``vdc_bringup.graph``)
"""

from __future__ import annotations

import dataclasses
from typing import Any

from rclpy.clock import Clock as RosClock
from rclpy.clock import ClockType
from rclpy.node import Node
from rosgraph_msgs.msg import Clock

from trajectory_gen.limits import ReferenceLimiter, ReferenceLimits, check_profile
from trajectory_gen.profiles import PROFILES, Profile, ProfileError, make_profile
from vdc_common.modes import Mode
from vdc_common.param_files import parameter_sources
from vdc_common.ranges import NON_NEGATIVE, POSITIVE
from vdc_common.units import NS_PER_S
from vdc_interfaces.msg import Reference
from vdc_ros_common import diagnostics, topics
from vdc_ros_common.node_main import run_node
from vdc_ros_common.params import (
    ParameterError,
    RangedParameters,
    declare_common,
    declare_realtime,
    declare_tree,
    parse_required,
    validate_changes,
)
from vdc_ros_common.timeutil import period_ns, to_ns, to_time

NODE_DEFAULTS: dict[str, Any] = {
    'profile': 'sine',
    'lookahead': 1,
    'duration': 0.0,
    'check_horizon': 300.0,
    'required_subscribers': ['reference=1'],
    **{f'limits.{f.name}': getattr(ReferenceLimits(), f.name)
       for f in dataclasses.fields(ReferenceLimits)},
}
READ_ONLY = ('lookahead', 'duration', 'check_horizon', 'required_subscribers')
DESCRIPTIONS = {
    'profile': f'profile kind: {" | ".join(PROFILES)} [-]',
    'lookahead': 'lock-step: references published ahead of the clock [ticks]',
    'duration': 'lock-step: no reference at or after this time, 0 = unbounded [s]',
    'check_horizon': 'start-up scan of the profile against the limits if unbounded [s]',
    'required_subscribers': "lock-step: the plant's list; /clock is followed once "
                            "reference's count is matched with our publisher [topic=count]",
    'limits.angle_min': 'lowest reference angle [rad]',
    'limits.angle_max': 'highest reference angle [rad]',
    'limits.velocity_max': 'largest |reference velocity| [rad/s]',
    'limits.acceleration_max': 'largest |reference acceleration| [rad/s^2]',
}


#: Valid ranges (``RangedParameters``): the node's own, the limits' and every profile's.
RANGES = {
    'lookahead': NON_NEGATIVE, 'duration': NON_NEGATIVE, 'check_horizon': POSITIVE,
    **{f'limits.{k}': v for k, v in ReferenceLimits.RANGES.items()},
    **{f'{kind}.{k}': v for kind, cls in PROFILES.items()
       for k, v in getattr(cls, 'RANGES', {}).items()},
}


def profile_defaults() -> dict[str, Any]:
    """Every profile's fields as ``<kind>.<field>`` defaults."""
    out: dict[str, Any] = {}
    for kind, cls in PROFILES.items():
        for f in dataclasses.fields(cls):
            value = getattr(cls(), f.name)
            out[f'{kind}.{f.name}'] = list(value) if isinstance(value, tuple) else value
    return out


#: Real time: how often the node looks whether ``reference`` has a subscriber [s].
SUBSCRIBER_CHECK = 0.05

class TrajectoryNode(RangedParameters, Node):
    """Reference publisher."""

    #: The node's default name (``ros2 run`` without ``-r __node:=``).
    NAME = 'trajectory_gen'

    def __init__(self) -> None:
        super().__init__(self.NAME)
        self.mode, self.period = declare_common(self)
        self.realtime = declare_realtime(self)  # applied by run_node once built
        self.values = declare_tree(self, {**NODE_DEFAULTS, **profile_defaults()}, DESCRIPTIONS,
                                   ranges=RANGES, read_only=READ_ONLY,
                                   sources=parameter_sources('trajectory.yaml'))
        values = self.values
        self.lookahead = int(values['lookahead'])
        RANGES['lookahead'].check('lookahead', self.lookahead, ParameterError)
        duration = float(values['duration'])
        RANGES['duration'].check('duration', duration, ParameterError)
        self.horizon = duration if duration > 0.0 else float(values['check_horizon'])
        RANGES['check_horizon'].check('check_horizon', self.horizon, ParameterError)
        self.profile, self.limiter = self.build(values)
        self.period_ns = period_ns(self.period)
        self.last_tick = int(round(duration / self.period)) - 1 if duration > 0.0 else None
        self.next_tick = 0
        self.clock_tick: int | None = None  # lock-step: the newest /clock tick seen
        self.sent: dict[int, Reference] = {}  # lock-step: references of ticks not yet passed
        self.pub = self.create_publisher(Reference, topics.REFERENCE, topics.DATA_QOS)
        self.reference_subscribers = parse_required(
            list(values['required_subscribers'])).get(topics.REFERENCE, 0)
        self.gate_timer = None
        if self.mode is Mode.LOCKSTEP:
            # The plant starts tick 0 once it sees our /clock subscription (its
            # required_subscribers count it), so that subscription waits until our publisher
            # has matched every reference subscriber of the plant's list: the plant's graph
            # count can run ahead of our own matching (reference 0..201 once went to no
            # recorder, in a graph started beside another).
            self.gate_timer = self.create_timer(
                0.02, self.on_gate, clock=RosClock(clock_type=ClockType.STEADY_TIME))
        else:
            self.timer = self.create_timer(self.period, self.on_timer)
            self.timer.cancel()  # until ``reference`` has a subscriber (on_subscribers)
            self.create_timer(SUBSCRIBER_CHECK, self.on_subscribers,
                              clock=RosClock(clock_type=ClockType.STEADY_TIME))
            self.on_subscribers()
        self.diagnostics = diagnostics.Diagnostics(self)
        self.create_timer(1.0, self.on_summary, clock=RosClock(clock_type=ClockType.STEADY_TIME))
        self.reported_clipped = 0
        validate_changes(self, self.values, self.apply_parameters)
        self.get_logger().info(f'{values["profile"]} reference, {self.mode}')

    def build(self, values: dict[str, Any]) -> tuple[Profile, ReferenceLimiter]:
        """Profile and limiter from parameter values, scanned against the limits.

        Raises:
            ProfileError: for an invalid profile or limit, or a profile outside the limits.
        """
        kind = str(values['profile'])
        if kind not in PROFILES:
            raise ParameterError(f'profile = {kind!r}: must be one of {sorted(PROFILES)}')
        prefix = f'{kind}.'
        fields = {k[len(prefix):]: (tuple(v) if isinstance(v, list) else v)
                  for k, v in values.items() if k.startswith(prefix)}
        profile = make_profile(kind, **fields)
        limits = ReferenceLimits(**{k[len('limits.'):]: float(v) for k, v in values.items()
                                    if k.startswith('limits.')}).validate()
        try:
            check_profile(profile, limits, self.horizon, self.period)
        except ProfileError as exc:
            raise ProfileError(f'{kind} profile refused: {exc}') from None
        return profile, ReferenceLimiter(limits)

    def apply_parameters(self, values: dict[str, Any]) -> None:
        """Run-time change: the new profile and limits pass the start-up checks or nothing."""
        profile, limiter = self.build(values)
        limiter.clipped = self.limiter.clipped
        self.profile, self.limiter = profile, limiter

    def on_gate(self) -> None:
        """Lock-step: follow /clock once ``reference`` has its subscribers matched."""
        if self.pub.get_subscription_count() < self.reference_subscribers:
            return
        if self.gate_timer is not None:
            self.destroy_timer(self.gate_timer)
            self.gate_timer = None
        self.create_subscription(Clock, '/clock', self.on_clock, topics.DATA_QOS)

    def on_subscribers(self) -> None:
        """Real-time: publish while ``reference`` has a subscriber, sleep while it has none."""
        wanted = self.pub.get_subscription_count() > 0
        if wanted and self.timer.is_canceled():
            self.timer.reset()
        elif not wanted and not self.timer.is_canceled():
            self.timer.cancel()

    def on_summary(self) -> None:
        """Once a second: clipped samples on /diagnostics (WARN while the count grows)."""
        clipped = self.limiter.clipped
        growing = clipped > self.reported_clipped
        if growing:
            self.get_logger().warning(f'{clipped - self.reported_clipped} reference samples '
                                      'clipped to limits.* in the last second')
        self.reported_clipped = clipped
        self.diagnostics.publish(diagnostics.WARN if growing else diagnostics.OK,
                                 'reference clipped to its limits' if growing else 'running',
                                 {'clipped samples [-]': clipped,
                                  'published samples [-]': self.next_tick})

    def publish(self, t: float, stamp_ns: int) -> Reference:
        """Publish (and return) the profile at time ``t`` [s] with the given stamp."""
        theta, omega, alpha, limited = self.limiter.apply(*self.profile(t))
        msg = Reference(angle=theta, velocity=omega, acceleration=alpha, limited=int(limited))
        msg.header.stamp = to_time(stamp_ns)
        self.pub.publish(msg)
        return msg

    def on_clock(self, msg: Clock) -> None:
        """Publish every reference up to the clock's tick plus the lookahead.

        The same /clock again (the plant re-sends an unanswered tick) publishes that tick's
        references again, the same messages: reference k may be what was lost.
        """
        tick = int(round(to_ns(msg.clock) / self.period_ns))
        if self.clock_tick is not None and tick <= self.clock_tick:
            for k in range(tick, self.next_tick):
                if k in self.sent:
                    self.pub.publish(self.sent[k])
            return
        self.clock_tick = tick
        for k in [k for k in self.sent if k < tick]:
            del self.sent[k]  # answered: the plant moved on
        last = tick + self.lookahead
        if self.last_tick is not None:
            last = min(last, self.last_tick)
        while self.next_tick <= last:
            k = self.next_tick
            self.sent[k] = self.publish(k * self.period, k * self.period_ns)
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
