"""ROS 2 node: the control law. Maps parameters and topics onto ``presets.make_controller``.

Subscribes ``encoder``, ``pressures`` and ``reference``; publishes ``valve_command`` and
``controller_status`` (every term of the law, the adaptive estimates and the loop timing).
The parameter ``law`` selects ``pid | vdc | vdc_bsi | vdc_adaptive``.

* ``lockstep``: the samples and the reference carry the tick's stamp; once all three of a
  tick are in, the law runs with dt = T and the command goes out with the same stamp.
* ``realtime``: each encoder message triggers the law with the latest pressures and
  reference; the status reports the measured period, its jitter and the latency from
  receiving the encoder message to publishing the command (wall clock). In lock-step the
  status reports the simulated period, zero jitter and zero latency, so that two runs
  record identical bags.

Fail-safes (``supervisor.*``, rules in ``vdc_controller.supervisor``): a NaN or infinite
input is rejected and counted and its period commands 0 V; when the encoder or pressures
have been silent for ``supervisor.stale_timeout`` on the node's clock (checked every
``supervisor.check_period``) the node commands 0 V until both are fresh again, then resumes
the law without a bump; angles and pressures outside their soft limits are flagged. Each
status carries the fault bits; fault transitions and counters go to ``/diagnostics``.
Parameter changes at run time (gains, limits) are validated as at start-up; ``law``,
``mode``, ``control_period`` and ``bsi_placement`` are read-only.

Run: ``ros2 run vdc_controller vdc_controller --ros-args --params-file config/controller.yaml
-p law:=vdc_bsi``
"""

from __future__ import annotations

import math
import time
from typing import Any

from builtin_interfaces.msg import Time
from rclpy.clock import Clock, ClockType
from rclpy.node import Node

from vdc_common.units import NS_PER_S
from vdc_controller import presets
from vdc_controller.pid import PidController, PidOutput
from vdc_controller.supervisor import Fault, InputSupervisor
from vdc_controller.types import Reference as LawReference
from vdc_controller.types import SensorSample, inputs_finite
from vdc_controller.vdc import ESTIMATE_NAMES, VdcOutput
from vdc_interfaces.msg import ChamberPressures, ControllerStatus, Encoder, Reference, ValveCommand
from vdc_ros_common import diagnostics, topics
from vdc_ros_common.node_main import run_node
from vdc_ros_common.params import ParameterError, declare_tree, validate_changes
from vdc_ros_common.timeutil import period_ns, to_ns

LAW_CODES = {'pid': ControllerStatus.LAW_PID, 'vdc': ControllerStatus.LAW_VDC,
             'vdc_bsi': ControllerStatus.LAW_VDC_BSI,
             'vdc_adaptive': ControllerStatus.LAW_VDC_ADAPTIVE}
PLACEMENT_CODES = {'none': ControllerStatus.PLACEMENT_NONE,
                   'valve': ControllerStatus.PLACEMENT_VALVE,
                   'motion': ControllerStatus.PLACEMENT_MOTION}
NAN = math.nan


DESCRIPTIONS = {
    'law': 'pid | vdc | vdc_bsi | vdc_adaptive',
    'mode': 'lockstep (stamp-matched ticks) | realtime (react to each encoder sample)',
    'control_period': 'nominal control period T [s]',
    'bsi_placement': 'backlash inverse placement for vdc_bsi/vdc_adaptive: valve | motion',
    'supervisor.stale_timeout': 'encoder/pressures older than this -> 0 V [s]',
    'supervisor.check_period': 'how often the age of the inputs is checked [s]',
    'supervisor.angle_min': 'soft limit: lower angles are flagged [rad]',
    'supervisor.angle_max': 'soft limit: higher angles are flagged [rad]',
    'supervisor.pressure_min': 'pressures below are flagged as implausible [Pa]',
    'supervisor.pressure_max': 'pressures above are flagged as over range [Pa]',
}
READ_ONLY = ('law', 'mode', 'control_period', 'bsi_placement')
STALE_BITS = Fault.STALE_ENCODER | Fault.STALE_PRESSURES


class ControllerNode(Node):
    """Runs one control law on the sensor topics."""

    def __init__(self) -> None:
        super().__init__('vdc_controller')
        self.values = declare_tree(self, {**presets.default_parameters(), 'mode': 'lockstep'},
                                   DESCRIPTIONS, read_only=READ_ONLY)
        values = dict(self.values)
        self.law = str(values.pop('law'))
        if self.law not in presets.LAWS:
            raise ParameterError(f'law = {self.law!r}: must be one of {presets.LAWS}')
        self.mode = str(values.pop('mode'))
        if self.mode not in ('lockstep', 'realtime'):
            raise ParameterError(f'mode = {self.mode!r}: must be lockstep or realtime')
        self.period = float(values['control_period'])
        if not 0.0 < self.period <= 0.1:
            raise ParameterError(f'control_period = {self.period}: must lie in (0, 0.1] s')
        self.period_ns = period_ns(self.period)
        self.controller = presets.make_controller(self.law, values, self.period)
        self.supervisor = InputSupervisor(presets.supervisor_config(values), self.period)
        placement = getattr(getattr(self.controller, 'config', None), 'bsi_placement', 'none')
        self.placement_code = PLACEMENT_CODES[placement]
        self.command_pub = self.create_publisher(ValveCommand, topics.VALVE_COMMAND,
                                                 topics.DATA_QOS)
        self.status_pub = self.create_publisher(ControllerStatus, topics.CONTROLLER_STATUS,
                                                topics.DATA_QOS)
        self.diagnostics = diagnostics.Diagnostics(self)
        qos = topics.subscription_qos(self.mode)
        self.create_subscription(Encoder, topics.ENCODER, self.on_encoder, qos)
        self.create_subscription(ChamberPressures, topics.PRESSURES, self.on_pressures, qos)
        self.create_subscription(Reference, topics.REFERENCE, self.on_reference, qos)
        self.encoders: dict[int, Encoder] = {}
        self.pressures: dict[int, ChamberPressures] = {}
        self.references: dict[int, Reference] = {}
        self.latest_pressures: ChamberPressures | None = None
        self.latest_reference: Reference | None = None
        self.tick = 0
        self.held_periods = 0
        self.range_flags = Fault.NONE
        self.last_wall: float | None = None
        # The check runs on the steady clock and reads the node's clock: in lock-step the
        # ages are simulated time (a paused simulation makes nothing stale), and no timer
        # depends on /clock.
        self.steady = Clock(clock_type=ClockType.STEADY_TIME)
        self.watchdog = self.create_timer(self.supervisor.config.check_period, self.on_watchdog,
                                          clock=self.steady)
        self.create_timer(1.0, self.on_summary, clock=self.steady)
        validate_changes(self, self.values, self.apply_parameters)
        self.get_logger().info(f'law {self.law} ({placement} backlash inverse), {self.mode}')

    def now(self) -> float:
        """The node's clock [s] (simulated time in lock-step)."""
        return self.get_clock().now().nanoseconds / NS_PER_S

    def apply_parameters(self, values: dict[str, Any]) -> None:
        """Run-time change: validate as at start-up, then retune keeping the law's state."""
        flat = {k: v for k, v in values.items() if k not in ('law', 'mode')}
        presets.validate_parameters(flat)  # raises before anything changes
        supervisor = presets.supervisor_config(flat)
        presets.retune(self.controller, self.law, flat)
        if supervisor.check_period != self.supervisor.config.check_period:
            self.destroy_timer(self.watchdog)
            self.watchdog = self.create_timer(supervisor.check_period, self.on_watchdog,
                                              clock=self.steady)
        self.supervisor.config = supervisor

    # --------------------------------------------------------------- callbacks
    def on_encoder(self, msg: Encoder) -> None:
        """Lock-step: buffer by stamp. Real-time: run the law now (0 V for a bad sample)."""
        received = time.monotonic()
        valid = self.supervisor.accept('encoder', (msg.angle,), self.now())
        if self.mode == 'lockstep':
            self.encoders[to_ns(msg.header.stamp)] = msg
            self.try_lockstep(received)
            return
        if not valid:
            self.hold(msg.header.stamp, Fault.NONFINITE_INPUT)
            return
        if self.latest_pressures is None or self.latest_reference is None:
            return
        if self.supervisor.stale:
            self.hold(msg.header.stamp, self.supervisor.stale)
            return
        self.step(msg, self.latest_pressures, self.latest_reference, received)

    def on_pressures(self, msg: ChamberPressures) -> None:
        """Buffer (lock-step) or keep the latest valid one (real-time)."""
        valid = self.supervisor.accept(
            'pressures', (msg.supply, msg.chamber_a, msg.chamber_b), self.now())
        if self.mode == 'lockstep':
            self.pressures[to_ns(msg.header.stamp)] = msg
            self.try_lockstep(time.monotonic())
        elif valid:
            self.latest_pressures = msg

    def on_reference(self, msg: Reference) -> None:
        """Buffer (lock-step) or keep the latest valid one (real-time)."""
        valid = self.supervisor.accept(
            'reference', (msg.angle, msg.velocity, msg.acceleration), self.now())
        if self.mode == 'lockstep':
            self.references[to_ns(msg.header.stamp)] = msg
            self.try_lockstep(time.monotonic())
        elif valid:
            self.latest_reference = msg

    def on_watchdog(self) -> None:
        """Every check period: 0 V while the encoder or the pressures are stale."""
        was = self.supervisor.stale
        flags = self.supervisor.stale_faults(self.now())
        if flags and not was:
            names = ', '.join(f.name.lower() for f in (Fault.STALE_ENCODER,
                                                       Fault.STALE_PRESSURES) if f & flags)
            text = f'{names}: no data for {self.supervisor.config.stale_timeout:g} s, 0 V'
            self.get_logger().error(text)
            self.diagnostics.publish(diagnostics.ERROR, text, self.counters(flags))
        elif was and not flags:
            text = 'inputs fresh again, law resumed'
            self.get_logger().info(text)
            self.diagnostics.publish(diagnostics.OK, text, self.counters(flags))
        if flags:
            self.hold(self.get_clock().now().to_msg(), flags)

    def on_summary(self) -> None:
        """Once a second: the fault counters on /diagnostics."""
        flags = self.supervisor.stale
        level = diagnostics.ERROR if flags else diagnostics.OK
        self.diagnostics.publish(level, 'stale inputs, 0 V' if flags else 'running',
                                 self.counters(flags))

    def counters(self, flags: Fault) -> dict[str, object]:
        """Diagnostic values: fault bits and counters."""
        sup = self.supervisor
        return {'faults [bits]': int(flags), 'periods run [-]': self.tick,
                'periods held at 0 V [-]': self.held_periods,
                'stale events [-]': sup.stale_events,
                **{f'rejected {k} [-]': n for k, n in sup.rejected.items()}}

    # -------------------------------------------------------------------- law
    def try_lockstep(self, received: float) -> None:
        """Run every tick whose encoder, pressure and reference messages are all in."""
        while True:
            stamp = self.tick * self.period_ns
            if not (stamp in self.encoders and stamp in self.pressures
                    and stamp in self.references):
                return
            self.step(self.encoders.pop(stamp), self.pressures.pop(stamp),
                      self.references.pop(stamp), received)

    def step(self, encoder: Encoder, pressures: ChamberPressures, reference: Reference,
             received: float) -> None:
        """One control period: law (or 0 V for a NaN input), command, status."""
        sample = SensorSample(encoder.angle, pressures.chamber_a, pressures.chamber_b,
                              pressures.supply)
        ref = LawReference(reference.angle, reference.velocity, reference.acceleration)
        if not inputs_finite(ref, sample):
            self.hold(encoder.header.stamp, Fault.NONFINITE_INPUT)
            self.tick += 1
            return
        if self.supervisor.release(to_ns(encoder.header.stamp) / NS_PER_S):
            self.controller.resume()
        out = self.controller.update(ref, sample, self.period)
        command = ValveCommand(voltage=out.u)
        command.header.stamp = encoder.header.stamp
        self.command_pub.publish(command)
        if self.mode == 'lockstep':
            # Simulated time: one period per tick, computed within it. Wall-clock figures
            # here would make two identical runs record different bags.
            period, latency = self.period, 0.0
        else:
            published = time.monotonic()
            period = NAN if self.last_wall is None else received - self.last_wall
            self.last_wall = received
            latency = published - received
        msg = self.status(encoder.header.stamp, ref, sample, out, period, latency)
        flags = self.supervisor.range_faults(sample)
        msg.faults = int(flags)
        self.status_pub.publish(msg)
        self.tick += 1
        if flags != self.range_flags:
            self.range_flags = flags
            text = (f'out of range: {flags.name.lower()}, angle {sample.theta:.4g} rad, '
                    f'p_s/p_A/p_B {sample.p_s:.4g}/{sample.p_a:.4g}/{sample.p_b:.4g} Pa'
                    if flags else 'inputs back in range')
            self.get_logger().warning(text)
            self.diagnostics.publish(diagnostics.WARN if flags else diagnostics.OK, text,
                                     self.counters(flags))

    def hold(self, stamp: Time, flags: Fault) -> None:
        """A period without the law: 0 V to the valve and a status saying why."""
        command = ValveCommand(voltage=0.0)
        command.header.stamp = stamp
        self.command_pub.publish(command)
        nan_ref = LawReference(NAN, NAN, NAN)
        msg = self.status(stamp, nan_ref, SensorSample(NAN, NAN, NAN, NAN),
                          self.controller.held(), NAN, NAN)
        msg.faults = int(flags)
        msg.law_held = True
        self.status_pub.publish(msg)
        self.held_periods += 1

    def status(self, stamp: Time, ref: LawReference, sample: SensorSample,
               out: PidOutput | VdcOutput, period: float, latency: float) -> ControllerStatus:
        """ControllerStatus of one period (NaN for terms this law does not have)."""
        msg = ControllerStatus()
        msg.header.stamp = stamp
        msg.law = LAW_CODES[self.law]
        msg.bsi_placement = self.placement_code
        msg.tick = self.tick
        msg.rejected_inputs = self.supervisor.rejected_total
        msg.stale_events = self.supervisor.stale_events
        msg.reference_angle = ref.theta
        msg.measured_angle = sample.theta
        msg.error = out.error
        msg.velocity_estimate = out.omega
        msg.command = out.u
        msg.saturated = bool(out.saturated)
        msg.period = period
        msg.jitter = period - self.period
        msg.latency = latency
        if isinstance(self.controller, PidController):
            assert isinstance(out, PidOutput)
            msg.p_term, msg.i_term, msg.d_term = out.p_term, out.i_term, out.d_term
            msg.command_before_inverse = out.u
            for name in ('required_velocity', 'required_acceleration', 'required_torque',
                         'required_force', 'pressure_force', 'required_force_rate',
                         'flow_function', 'backlash_offset'):
                setattr(msg, name, NAN)
            msg.valve_inverse_feasible = True
            msg.theta_b = [NAN] * 3
            msg.estimates = [NAN] * len(ESTIMATE_NAMES)
            return msg
        assert isinstance(out, VdcOutput)
        msg.required_velocity = out.omega_r
        msg.required_acceleration = out.omega_r_dot
        msg.required_torque = out.tau_r
        msg.required_force = out.f_pr
        msg.pressure_force = out.f_p
        msg.required_force_rate = out.f_pr_dot
        msg.flow_function = out.u_fd
        msg.valve_inverse_feasible = bool(out.feasible)
        msg.p_term = msg.i_term = msg.d_term = NAN
        msg.command_before_inverse = out.u_d
        msg.theta_b = list(out.theta_b) if out.theta_b is not None else [NAN] * 3
        msg.backlash_offset = out.backlash_offset
        msg.estimates = list(out.estimates)
        return msg


def main(args: list[str] | None = None) -> int:
    """Entry point of ``ros2 run vdc_controller vdc_controller``."""
    return run_node(ControllerNode, args)


if __name__ == '__main__':
    raise SystemExit(main())
