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

Run: ``ros2 run vdc_controller vdc_controller --ros-args --params-file config/controller.yaml
-p law:=vdc_bsi``
"""

from __future__ import annotations

import math
import time

from rclpy.node import Node

from vdc_controller import presets
from vdc_controller.pid import PidController, PidOutput
from vdc_controller.types import Reference as LawReference
from vdc_controller.types import SensorSample
from vdc_controller.vdc import ESTIMATE_NAMES, VdcOutput
from vdc_interfaces.msg import ChamberPressures, ControllerStatus, Encoder, Reference, ValveCommand
from vdc_ros_common import topics
from vdc_ros_common.node_main import run_node
from vdc_ros_common.params import ParameterError, declare_tree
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
}


class ControllerNode(Node):
    """Runs one control law on the sensor topics."""

    def __init__(self) -> None:
        super().__init__('vdc_controller')
        values = declare_tree(self, {**presets.default_parameters(), 'mode': 'lockstep'},
                              DESCRIPTIONS)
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
        placement = getattr(getattr(self.controller, 'config', None), 'bsi_placement', 'none')
        self.placement_code = PLACEMENT_CODES[placement]
        self.command_pub = self.create_publisher(ValveCommand, topics.VALVE_COMMAND,
                                                 topics.DATA_QOS)
        self.status_pub = self.create_publisher(ControllerStatus, topics.CONTROLLER_STATUS,
                                                topics.DATA_QOS)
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
        self.last_wall: float | None = None
        self.get_logger().info(f'law {self.law} ({placement} backlash inverse), {self.mode}')

    # --------------------------------------------------------------- callbacks
    def on_encoder(self, msg: Encoder) -> None:
        """Lock-step: buffer by stamp. Real-time: run the law now."""
        received = time.monotonic()
        if self.mode == 'lockstep':
            self.encoders[to_ns(msg.header.stamp)] = msg
            self.try_lockstep(received)
            return
        if self.latest_pressures is None or self.latest_reference is None:
            return
        self.step(msg, self.latest_pressures, self.latest_reference, received)

    def on_pressures(self, msg: ChamberPressures) -> None:
        """Buffer (lock-step) or keep the latest (real-time)."""
        if self.mode == 'lockstep':
            self.pressures[to_ns(msg.header.stamp)] = msg
            self.try_lockstep(time.monotonic())
        else:
            self.latest_pressures = msg

    def on_reference(self, msg: Reference) -> None:
        """Buffer (lock-step) or keep the latest (real-time)."""
        if self.mode == 'lockstep':
            self.references[to_ns(msg.header.stamp)] = msg
            self.try_lockstep(time.monotonic())
        else:
            self.latest_reference = msg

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
        """One control period: law, command, status."""
        sample = SensorSample(encoder.angle, pressures.chamber_a, pressures.chamber_b,
                              pressures.supply)
        ref = LawReference(reference.angle, reference.velocity, reference.acceleration)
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
        self.status_pub.publish(self.status(encoder, ref, sample, out, period, latency))
        self.tick += 1

    def status(self, encoder: Encoder, ref: LawReference, sample: SensorSample,
               out: PidOutput | VdcOutput, period: float, latency: float) -> ControllerStatus:
        """ControllerStatus of one period (NaN for terms this law does not have)."""
        msg = ControllerStatus()
        msg.header.stamp = encoder.header.stamp
        msg.law = LAW_CODES[self.law]
        msg.bsi_placement = self.placement_code
        msg.tick = self.tick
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
