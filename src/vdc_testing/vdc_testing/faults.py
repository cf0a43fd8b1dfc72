"""Fault injection on the real nodes: each fault, the reaction, its time, what is lost.

Every fault runs the suite's installed node executables as processes over real DDS. A
probe node in this process plays the missing parts of the rig (a 1 kHz sensor stream for a
controller, a command stream for the plant), injects the fault and timestamps what comes
back on the monotonic clock. The groups:

* ``controller``: stale encoder / pressures, resume, a NaN burst, out-of-range angle and
  pressure, run-time parameter changes (one controller process, real time).
* ``controller_lockstep``: NaN and infinite encoder, pressure and reference bursts, where
  every message is delivered and the counts are exact (the probe drives the clock).
* ``plant``: NaN, infinite and out-of-range commands, commands that stop (real time).
* ``graph``: the controller process SIGKILLed in a running real-time graph.
* ``trajectory``: an invalid profile, a profile beyond the limits, a run-time change beyond
  them.
* ``recorder``: SIGINT, SIGTERM, SIGKILL at a random moment (then ``recover``), a bag that
  cannot be created, a full disk mid-run (``RLIMIT_FSIZE``), a gap in a stream.
* ``parameters``: bad YAML values (negative gain, Gamma outside (0, 2), bounds without the
  initial estimate, wrong type).

Every threshold a row is judged by (stale timeout, check period, soft limits, initial
angle, dead-man timeout, reference limits, control period) is read from the parameter files
the nodes are started with (``config/*.yaml`` through ``vdc_experiments.config``:
``Thresholds``), so the harness checks what it injects into.

Run ``python -m vdc_testing.faults`` (``make faults``): it prints the table and rewrites the
fault table of ``docs/faults.md`` between its markers (``--doc``).
``src/vdc_testing/test/test_faults.py`` runs the same groups and asserts every row.
"""

from __future__ import annotations

import argparse
import functools
import math
import os
import random
import resource
import signal
import subprocess
import sys
import tempfile
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from vdc_bags import bagio, recover
from vdc_bags.recorder_node import DEFAULTS as RECORDER_DEFAULTS
from vdc_bringup import graph
from vdc_common.modes import Mode
from vdc_common.units import NS_PER_S
from vdc_experiments import config
from vdc_ros_common.timeutil import period_ns as to_period_ns
from vdc_ros_common.timeutil import to_ns
from vdc_testing.probe_node import Probe, Stream, status_values
from vdc_testing.rig_priority import rig_priority

SLACK = 0.015  # [s] allowed scheduling delay of a Python node on a loaded 2-core machine
BEGIN, END = '<!-- faults:begin -->', '<!-- faults:end -->'
#: Where ``make faults`` writes the table (between BEGIN and END).
FAULTS_DOC = Path('docs') / 'faults.md'


@dataclass(frozen=True)
class Thresholds:
    """The numbers the rows are judged by, from the parameter files the nodes get.

    Attributes:
        control_period: T [s] (common.yaml ``control_period``).
        stale_timeout: controller.yaml ``supervisor.stale_timeout`` [s].
        check_period: controller.yaml ``supervisor.check_period`` [s].
        angle_min, angle_max: controller.yaml ``supervisor.angle_min/max`` [rad].
        pressure_max: controller.yaml ``supervisor.pressure_max`` [Pa].
        initial_angle: plant.yaml ``sim.initial_angle`` [rad] (the probe's rig rests there).
        supply_pressure: plant.yaml ``supply_pressure`` [Pa].
        command_timeout: plant.yaml ``sim.command_timeout`` [s] (the plant's dead-man).
        reference_angle_min, reference_angle_max: trajectory.yaml ``limits.angle_min/max``.
        velocity_max: trajectory.yaml ``limits.velocity_max`` [rad/s].
        acceleration_max: trajectory.yaml ``limits.acceleration_max`` [rad/s^2].
        flush_period: the recorder's ``flush_period`` [s] (its default: no file sets it).
    """

    control_period: float
    stale_timeout: float
    check_period: float
    angle_min: float
    angle_max: float
    pressure_max: float
    initial_angle: float
    supply_pressure: float
    command_timeout: float
    reference_angle_min: float
    reference_angle_max: float
    velocity_max: float
    acceleration_max: float
    flush_period: float

    @classmethod
    def from_config(cls) -> Thresholds:
        """Read every threshold from ``config/`` (``vdc_experiments.config.CONFIG_DIR``)."""
        controller = config.controller_parameters()
        plant = config.plant_settings()
        trajectory = config.trajectory_parameters()
        return cls(
            control_period=float(config.common_parameters()['control_period']),
            stale_timeout=float(controller['supervisor.stale_timeout']),
            check_period=float(controller['supervisor.check_period']),
            angle_min=float(controller['supervisor.angle_min']),
            angle_max=float(controller['supervisor.angle_max']),
            pressure_max=float(controller['supervisor.pressure_max']),
            initial_angle=float(plant['initial_angle']),
            supply_pressure=config.plant_params().supply_pressure,
            command_timeout=float(plant['command_timeout']),
            reference_angle_min=float(trajectory['limits.angle_min']),
            reference_angle_max=float(trajectory['limits.angle_max']),
            velocity_max=float(trajectory['limits.velocity_max']),
            acceleration_max=float(trajectory['limits.acceleration_max']),
            flush_period=float(RECORDER_DEFAULTS['flush_period']))

    def reference_inside(self, angle: float, velocity: float, acceleration: float) -> bool:
        """A reference sample within trajectory.yaml's ``limits.*``."""
        return (self.reference_angle_min <= angle <= self.reference_angle_max
                and abs(velocity) <= self.velocity_max
                and abs(acceleration) <= self.acceleration_max)


LIMITS = Thresholds.from_config()


@dataclass
class FaultResult:
    """One row of the fault table.

    Attributes:
        fault: what was injected.
        node: the node under test.
        reaction: what the suite did.
        reaction_time: measured time from injection to the reaction [s], or None.
        lost: what was lost.
        passed: the reaction met its specification.
        detail: the numbers behind ``passed``.
    """

    fault: str
    node: str
    reaction: str
    reaction_time: float | None
    lost: str
    passed: bool
    detail: str = ''


def ms(seconds: float | None) -> str:
    """Seconds as milliseconds text."""
    return '-' if seconds is None else f'{seconds * 1e3:.1f} ms'


def start_refusal(node: str, overrides: dict[str, Any] | None, yaml_text: str | None,
                  tmp: Path) -> tuple[int, float, str]:
    """Start ``node`` with bad settings; (exit code, time to exit [s], output)."""
    extra: list[str] = []
    if yaml_text is not None:
        path = tmp / f'{node}_bad.yaml'
        path.write_text(yaml_text)
        extra = ['--params-file', str(path)]
    cmd = graph.node_command(node, overrides) + extra
    start = time.monotonic()
    result = subprocess.run(cmd, capture_output=True, text=True, timeout=60)
    return result.returncode, time.monotonic() - start, result.stdout + result.stderr


def fatal_line(output: str) -> str:
    """The node's [FATAL] line, shortened for the table."""
    for line in output.splitlines():
        if '[FATAL]' in line:
            text = line.split(']: ', 1)[-1]
            return text if len(text) < 110 else text[:107] + '...'
    return output.strip().splitlines()[-1] if output.strip() else ''


# ------------------------------------------------------------------------ controller
#: The probe's rig at rest: the plant's initial angle and supply pressure, chambers between.
SENSOR = {'angle': LIMITS.initial_angle, 'p_s': LIMITS.supply_pressure, 'p_a': 45e5,
          'p_b': 35e5}
#: Injected beyond the controller's soft limits (supervisor.angle_max, pressure_max).
BAD_ANGLE, BAD_SUPPLY = 1.5, 300e5
if not (BAD_ANGLE > LIMITS.angle_max and BAD_SUPPLY > LIMITS.pressure_max):
    raise ValueError(f'faults: {BAD_ANGLE} rad / {BAD_SUPPLY} Pa are not beyond the soft '
                     f'limits of controller.yaml ({LIMITS.angle_max}, {LIMITS.pressure_max})')


#: Period of the probe's sensor stream to a real-time controller [s]: 250 Hz leaves the
#: Python controller time to spare on a loaded 2-core machine; the stale timeout is still
#: five periods.
RIG_PERIOD = 0.004


class RigStream:
    """The probe as plant and trajectory: encoder, pressures and reference every 4 ms."""

    def __init__(self, probe: Probe) -> None:
        self.probe = probe
        self.encoder_on = True
        self.pressures_on = True
        self.angle = SENSOR['angle']
        self.supply = SENSOR['p_s']
        self.bad: dict[str, int] = {}  # topic -> remaining NaN/inf messages
        self.bad_value = math.nan
        self.last_sent: dict[str, float] = {}  # topic -> monotonic time of the last one [s]
        self.last_stamp: dict[str, float] = {}  # topic -> its header stamp [s, system clock]
        self.stream = Stream(self.send, RIG_PERIOD)

    def inject(self, topic: str, count: int, value: float = math.nan) -> float:
        """Send ``count`` messages of ``topic`` with ``value``; the time of the first [s]."""
        self.bad_value = value
        self.bad[topic] = count
        while self.bad.get(topic, 0) == count:
            time.sleep(0.0005)
        return self.last_sent[topic]

    def _take_bad(self, topic: str) -> bool:
        n = self.bad.get(topic, 0)
        if n > 0:
            self.bad[topic] = n - 1
            return True
        return False

    def send(self, k: int) -> None:
        """One period of the stream."""
        p = self.probe
        bad = self.bad_value
        if self.encoder_on:
            angle = bad if self._take_bad('encoder') else self.angle
            self._sent('encoder', p.publish('encoder', counts=0, angle=angle))
        if self.pressures_on:
            a = bad if self._take_bad('pressures') else SENSOR['p_a']
            self._sent('pressures', p.publish('pressures', supply=self.supply, chamber_a=a,
                                              chamber_b=SENSOR['p_b']))
        ref = bad if self._take_bad('reference') else SENSOR['angle'] + 0.01745
        self._sent('reference', p.publish('reference', angle=ref, velocity=0.0,
                                          acceleration=0.0))

    def _sent(self, topic: str, msg: Any) -> None:
        self.last_sent[topic] = time.monotonic()
        self.last_stamp[topic] = to_ns(msg.header.stamp) / NS_PER_S


@dataclass(frozen=True)
class StaleReaction:
    """How a controller answered a sensor stream that stopped.

    Attributes:
        hit: (probe receive time [s, monotonic], status): the first status with the fault
            bit and the law held, or None.
        at_probe: last message sent -> that status in the probe's callback [s].
        at_controller: last message stamped -> that status published by the controller
            [s] (the middleware's source time): the controller's own reaction, without the
            probe's receive delay. Falls back to ``at_probe`` where the RMW gives no times.
        probe_lag: the status's DDS reception -> the probe's callback [s], or None.
    """

    hit: tuple[float, Any] | None
    at_probe: float | None
    at_controller: float | None
    probe_lag: float | None

    def text(self, stale: float) -> str:
        """The row's detail."""
        return (f'last {ms(self.at_controller)} before the controller published the 0 V '
                f'status (timeout {ms(stale)}); the probe got it after {ms(self.at_probe)}, '
                f'its callback {ms(self.probe_lag)} after the DDS reception')


def stale_reaction(rig: RigStream, topic: str, bit: int) -> StaleReaction:
    """Wait for the controller's answer to ``topic`` having stopped (fault ``bit``)."""
    status = rig.probe.rx['controller_status']
    t_last, stamp = rig.last_sent[topic], rig.last_stamp[topic]
    hit = status.first(t_last, lambda m: bool(m.faults & bit) and m.law_held)
    if hit is None:
        return StaleReaction(None, None, None, None)
    at_probe = hit[0] - t_last
    published = status.published(hit[1])
    at_controller = at_probe if published is None else published - stamp
    return StaleReaction(hit, at_probe, at_controller, status.lag(hit[1]))




def at_rig_priority(group: Callable[[Path], list[FaultResult]]
                    ) -> Callable[[Path], list[FaultResult]]:
    """A real-time group as on a rig: this process, playing the 1 kHz side, at SCHED_FIFO 40.

    The node under test runs with ``config/realtime.yaml`` (SCHED_FIFO 50). With both at
    normal priority, under the background load the harness's own streams once paused for
    longer than the stale timeout just before a fault was injected, and the controller's
    (correct) stale flag was taken for a reaction 0.8 ms after the stop.
    """
    @functools.wraps(group)
    def run(tmp: Path) -> list[FaultResult]:
        with rig_priority():
            return group(tmp)

    return run


@at_rig_priority
def controller_faults(tmp: Path) -> list[FaultResult]:
    """Faults on the inputs of a real controller process (real-time mode, law pid)."""
    rows: list[FaultResult] = []
    probe = Probe(watch=('valve_command', 'controller_status', 'diagnostics'))
    g = graph.Graph()
    try:
        g.start('controller', graph.node_command(
            'controller', {'law': 'pid', 'mode': Mode.REALTIME}, realtime=True),
            tmp / 'logs_controller')
        probe.wait_for_subscribers('encoder')
        probe.wait_for_subscribers('reference')
        rig = RigStream(probe)
        flowing = probe.rx['valve_command'].first(time.monotonic(), lambda m: True, 20.0)
        if flowing is None:
            raise graph.GraphError('controller sent no command:\n' + g.tail('controller'))
        time.sleep(1.0)
        status = probe.rx['controller_status']

        # 1, 2: the encoder stops; resume.
        u_before = probe.rx['valve_command'].last()[1].voltage
        stale, check = LIMITS.stale_timeout, LIMITS.check_period

        def in_time(answer: StaleReaction) -> bool:
            return answer.at_controller is not None and (
                stale <= answer.at_controller <= stale + check + SLACK)

        rig.encoder_on = False
        answer = stale_reaction(rig, 'encoder', 1)
        hit = answer.hit
        zero = hit is not None and all(
            m.voltage == 0.0 for t, m in probe.rx['valve_command'].since(hit[0]))
        time.sleep(0.3)
        rows.append(FaultResult(
            'encoder stream stops', 'controller',
            'STALE_ENCODER, 0 V held, /diagnostics ERROR', answer.at_controller,
            'no data lost; the law is held until fresh data', zero and in_time(answer),
            f'encoder {answer.text(stale)}'))
        t_on = time.monotonic()
        rig.encoder_on = True
        hit = status.first(t_on, lambda m: not m.law_held)
        reaction = None if hit is None else hit[0] - t_on
        time.sleep(0.1)
        # The command of the first resumed period arrives just before its status.
        resumed = [m for _, m in probe.rx['valve_command'].since(hit[0] - 0.005)
                   if m.voltage != 0.0][:5] if hit else []
        jump = max((abs(m.voltage - u_before) for m in resumed), default=math.inf)
        rows.append(FaultResult(
            'encoder stream returns after 0.3 s', 'controller',
            'law resumes; filters restarted, integral kept', reaction,
            '0.3 s of control (0 V)', hit is not None and jump < 0.01,
            f'command jump at resume {jump:.2e} V (before {u_before:.4f} V)'))
        time.sleep(0.5)

        # 3: the pressures stop.
        rig.pressures_on = False
        answer = stale_reaction(rig, 'pressures', 2)
        time.sleep(0.2)
        rig.pressures_on = True
        rows.append(FaultResult(
            'pressure stream stops', 'controller', 'STALE_PRESSURES, 0 V held',
            answer.at_controller, 'no data lost; the law is held until fresh data',
            in_time(answer), f'pressures {answer.text(stale)}'))
        time.sleep(0.5)

        # 4: a NaN burst on the encoder in real time (the queue keeps the newest only).
        before = status.last()[1].rejected_inputs
        t0 = rig.inject('encoder', 50, math.nan)
        time.sleep(0.3)
        after = [m for _, m in status.since(t0)]
        rejected = after[-1].rejected_inputs - before if after else 0
        commands = [m.voltage for _, m in probe.rx['valve_command'].since(t0)]
        finite = all(math.isfinite(v) for v in commands)
        hit = status.first(t0, lambda m: m.law_held and bool(m.faults & 4), 0.1)
        reaction = None if hit is None else hit[0] - t0
        rows.append(FaultResult(
            'NaN burst on encoder (real time, 50 samples)', 'controller',
            f'each NaN sample seen: rejected, counted, 0 V; stale after {stale * 1e3:g} ms',
            reaction,
            f'{sum(m.law_held for m in after)} periods at 0 V',
            hit is not None and 0 < rejected <= 50 and finite,
            f'{rejected} of 50 seen and rejected (real-time queue depth 1), '
            f'{len(commands)} commands all finite: {finite}'))
        time.sleep(0.3)

        # 7, 8: out-of-range angle and pressure.
        for label, setup, bit, restore in (
                (f'angle beyond soft limit ({BAD_ANGLE:g} rad)',
                 lambda: setattr(rig, 'angle', BAD_ANGLE), 8,
                 lambda: setattr(rig, 'angle', SENSOR['angle'])),
                (f'supply pressure over range ({BAD_SUPPLY / 1e5:g} bar)',
                 lambda: setattr(rig, 'supply', BAD_SUPPLY), 16,
                 lambda: setattr(rig, 'supply', SENSOR['p_s']))):
            t0 = time.monotonic()
            setup()
            hit = status.first(t0, lambda m, b=bit: bool(m.faults & b))
            diag = probe.diagnostic(t0, 'vdc_controller', 'out of range')
            time.sleep(0.2)
            restore()
            reaction = None if hit is None else hit[0] - t0
            rows.append(FaultResult(
                label, 'controller', 'flagged in every status, /diagnostics WARN',
                reaction, 'none', hit is not None and diag is not None,
                f'first flagged status {ms(reaction)}; diagnostics seen: {diag is not None}'))
            time.sleep(0.3)

        # 9, 10: run-time parameter changes.
        t0 = time.monotonic()
        results = probe.set_parameters('/vdc_controller', {'pid.kp': -1.0})
        reaction = time.monotonic() - t0
        ok = not results[0].successful and 'pid.kp' in results[0].reason
        good = probe.set_parameters('/vdc_controller', {'pid.kp': 6.0})[0].successful
        rows.append(FaultResult(
            'run time: pid.kp := -1 (set_parameters)', 'controller',
            'refused with the start-up validation message; 6.0 then accepted', reaction,
            'none', ok and good, f'reason: {results[0].reason!r}; valid change accepted: '
            f'{good}'))
        t0 = time.monotonic()
        results = probe.set_parameters('/vdc_controller', {'law': 'vdc'})
        reaction = time.monotonic() - t0
        rows.append(FaultResult(
            'run time: law := vdc (read-only)', 'controller', 'refused: read-only',
            reaction, 'none', not results[0].successful,
            f'reason: {results[0].reason!r}'))
        rig.stream.stop()
    finally:
        g.stop()
        probe.close()
    return rows


def controller_lockstep_faults(tmp: Path) -> list[FaultResult]:
    """NaN and infinite inputs to a lock-step controller: every message is delivered."""
    rows: list[FaultResult] = []
    probe = Probe(watch=('valve_command', 'controller_status'), clock=True)
    g = graph.Graph()
    period_ns = to_period_ns(LIMITS.control_period)
    try:
        g.start('controller', graph.node_command('controller', {'law': 'pid'},
                                                 use_sim_time=True), tmp / 'logs_lockstep')
        for topic in ('encoder', 'pressures', 'reference'):
            probe.wait_for_subscribers(topic)
        deadline = time.monotonic() + 30.0
        while probe.clock_pub.get_subscription_count() < 1 and time.monotonic() < deadline:
            time.sleep(0.05)
        time.sleep(0.5)
        good = (SENSOR['p_s'], SENSOR['p_a'], SENSOR['p_b'])
        angle, ref = SENSOR['angle'], SENSOR['angle'] + 0.01745
        k = 0
        for _ in range(100):
            probe.lockstep_tick(k, period_ns, angle, good, ref)
            k += 1
        for label, count, bad in (
                ('NaN burst on encoder (lock-step, 50 ticks)', 50,
                 lambda: (math.nan, good, ref)),
                ('inf burst on pressures (lock-step, 10 ticks)', 10,
                 lambda: (angle, (SENSOR['p_s'], math.inf, SENSOR['p_b']), ref)),
                ('NaN burst on reference (lock-step, 50 ticks)', 50,
                 lambda: (angle, good, math.nan))):
            before = probe.rx['controller_status'].last()[1].rejected_inputs
            first_tick = k
            times, commands = [], []
            for _ in range(count):
                a, pr, r = bad()
                t0 = time.monotonic()
                commands.append(probe.lockstep_tick(k, period_ns, a, pr, r).voltage)
                times.append(time.monotonic() - t0)
                k += 1
            for _ in range(50):
                commands.append(probe.lockstep_tick(k, period_ns, angle, good, ref).voltage)
                k += 1
            time.sleep(0.2)
            statuses = {m.tick: m for _, m in probe.rx['controller_status'].since(0.0)}
            burst = [statuses.get(t) for t in range(first_tick, first_tick + count)]
            held = all(m is not None and m.law_held and m.faults & 4 and m.command == 0.0
                       for m in burst)
            resumed = all(not statuses[t].law_held for t in range(first_tick + count, k))
            rejected = statuses[k - 1].rejected_inputs - before
            finite = all(math.isfinite(v) for v in commands)
            rows.append(FaultResult(
                label, 'controller', 'each rejected and counted; its tick answered with 0 V',
                sorted(times)[len(times) // 2], f'{count} ticks of control (0 V)',
                held and resumed and rejected == count and finite,
                f'rejected {rejected}/{count}; burst ticks held at 0 V: {held}; law resumed '
                f'after: {resumed}; median tick round trip {ms(sorted(times)[len(times) // 2])}'
                ))
    finally:
        g.stop()
        probe.close()
    return rows


# ----------------------------------------------------------------------------- plant
@at_rig_priority
def plant_faults(tmp: Path) -> list[FaultResult]:
    """Faults on the command input of a real plant process (real-time mode)."""
    rows: list[FaultResult] = []
    probe = Probe(watch=('diagnostics', 'encoder'))
    g = graph.Graph()
    state = {'voltage': 1.0, 'on': True, 'last': 0.0}

    def send(k: int) -> None:
        if state['on']:
            probe.publish('valve_command', voltage=state['voltage'])
            state['last'] = time.monotonic()
    try:
        # No controller: the plant's start gate waits for the probe's encoder subscription.
        g.start('plant', graph.node_command('plant', {
            'mode': Mode.REALTIME, 'sim.duration': 0.0,
            'sim.required_subscribers': ['encoder=1']}, realtime=True), tmp / 'logs_plant')
        probe.wait_for_subscribers('valve_command')
        if probe.rx['encoder'].first(time.monotonic(), lambda m: True, 20.0) is None:
            raise graph.GraphError('plant sent no sample:\n' + g.tail('plant'))
        stream = Stream(send)
        if probe.diagnostic(0.0, 'hydraulic_plant_sim', 'valid commands again', 10.0) is None:
            raise graph.GraphError('plant did not take the commands:\n' + g.tail('plant'))
        time.sleep(0.3)
        for label, value in (('NaN command', math.nan), ('+inf command', math.inf),
                             ('50 V command (limit 10 V)', 50.0)):
            t0 = time.monotonic()
            state['voltage'] = value
            hit = probe.diagnostic(t0, 'hydraulic_plant_sim', 'rejected command')
            time.sleep(0.05)  # 50 invalid commands: longer than the dead-man's timeout
            t_valid = time.monotonic()
            state['voltage'] = 1.0
            # The plant's report that valid commands came back carries the voltage it then
            # applies. (Not the next report of any kind: a plant still working through the
            # queued invalid commands under load reports those rejections after t_valid.)
            summary = probe.diagnostic(t_valid, 'hydraulic_plant_sim', 'valid commands again',
                                       2.5)
            applied = float(status_values(summary[1]).get('applied voltage [V]', 'nan')) \
                if summary else math.nan
            time.sleep(0.2)
            reaction = None if hit is None else hit[0] - t0
            rows.append(FaultResult(
                label, 'plant_sim', 'rejected and counted, 0 V applied, /diagnostics WARN',
                reaction, 'the rejected commands (0 V instead)',
                hit is not None and applied == 1.0,
                f'first rejection report {ms(reaction)}; valid 1 V applied again: '
                f'{applied == 1.0}'))
        # Commands stop: the dead-man.
        state['on'] = False
        time.sleep(0.002)
        t_last = state['last']
        hit = probe.diagnostic(t_last, 'hydraulic_plant_sim', 'dead-man')
        age = float(status_values(hit[1]).get('command age [s]', 'nan')) if hit else None
        reaction = None if hit is None else hit[0] - t_last
        rows.append(FaultResult(
            'valve commands stop', 'plant_sim', 'dead-man: 0 V applied, /diagnostics WARN',
            age, 'none', age is not None
            and LIMITS.command_timeout <= age <= LIMITS.command_timeout + SLACK,
            f'command age when 0 V applied {ms(age)} (plant clock); report received '
            f'{ms(reaction)} after the last command'))
        stream.stop()
    finally:
        g.stop()
        probe.close()
    return rows


# ----------------------------------------------------------------------------- graph
def killed_controller(tmp: Path) -> list[FaultResult]:
    """SIGKILL the controller of a running real-time graph; the plant's dead-man acts.

    The plant applies the dead-man on its 1 kHz tick: 0 V from the first tick at which the
    last valid command is older than the timeout, never at an earlier one (the tick before
    it, ``age - tick interval``, was inside the timeout). That holds however late the tick
    comes; how late it comes is the host's: at normal priority on a host 3.8x slower than
    this one, 0 V came at a command age of 39 ms. The age is reported, and bounded by the
    timeout plus ``SLACK`` where the loop runs as on a rig (``test_bridge.py``).
    """
    probe = Probe(watch=('valve_command', 'diagnostics'), latest=('valve_command',))
    g = graph.start_realtime('vdc_bsi', 0.0, tmp / 'logs_killed', None)
    try:
        if probe.rx['valve_command'].first(time.monotonic(), lambda m: True, 30.0) is None:
            raise graph.GraphError('no command in the graph:\n' + g.tail('controller'))
        # The plant's report must be able to reach the probe: under load, discovery of the
        # plant's /diagnostics writer can lag the controller's (its summary comes once a second).
        if probe.diagnostic(0.0, 'hydraulic_plant_sim', '', 30.0) is None:
            raise graph.GraphError('no /diagnostics from the plant:\n' + g.tail('plant'))
        time.sleep(1.0)
        g.processes['controller'].send_signal(signal.SIGKILL)
        t_kill = time.monotonic()
        g.processes['controller'].wait(timeout=5.0)
        last = probe.rx['valve_command'].last()[0]
        hit = probe.diagnostic(last, 'hydraulic_plant_sim', 'dead-man')
        values = status_values(hit[1]) if hit else {}
        age = float(values['command age [s]']) if hit else None
        interval = float(values.get('tick interval [s]', 'nan'))
        timeout = LIMITS.command_timeout
        # 0 V at the first tick past the timeout: not before it, and not a tick later
        first_tick = age is not None and timeout < age and age - interval <= timeout
        before = None if age is None else age - interval
        return [FaultResult(
            'controller process SIGKILLed mid-run', 'plant_sim',
            'dead-man: 0 V from the first tick past the timeout', age,
            'control; the arm holds at 0 V (closed centre)', first_tick,
            f'last valid command age when 0 V applied {ms(age)}, {ms(before)} at the tick '
            f'before; kill -> report '
            f'{ms(None if hit is None else hit[0] - t_kill)}'
            + ('' if hit else '; plant log:\n' + g.tail('plant')))]
    finally:
        g.stop()
        probe.close()


# ------------------------------------------------------------------------ trajectory
def trajectory_faults(tmp: Path) -> list[FaultResult]:
    """Bad profiles at start-up and at run time."""
    rows = []
    for label, overrides, words in (
            ('sine.frequency := -1 (invalid profile)', {'sine.frequency': -1.0},
             'sine.frequency'),
            ('sine.amplitude := 1 rad (beyond limits.angle_min)', {'sine.amplitude': 1.0},
             'limits.angle')):
        code, elapsed, out = start_refusal('trajectory', overrides, None, tmp)
        rows.append(FaultResult(label, 'trajectory_gen', f'refused at start-up, exit {code}',
                                elapsed, 'nothing published', code == 2 and words in out
                                and 'Traceback' not in out, fatal_line(out)))
    probe = Probe(watch=('reference',))
    g = graph.Graph()
    try:
        g.start('trajectory', graph.node_command('trajectory', {'mode': Mode.REALTIME}),
                tmp / 'logs_trajectory')
        if probe.rx['reference'].first(time.monotonic(), lambda m: True, 20.0) is None:
            raise graph.GraphError('no reference:\n' + g.tail('trajectory'))
        t0 = time.monotonic()
        results = probe.set_parameters('/trajectory_gen', {'sine.amplitude': 1.0})
        reaction = time.monotonic() - t0
        time.sleep(0.3)
        refs = [m for _, m in probe.rx['reference'].since(t0)]
        inside = all(LIMITS.reference_angle_min <= m.angle <= LIMITS.reference_angle_max
                     and m.limited == 0 for m in refs)
        rows.append(FaultResult(
            'run time: sine.amplitude := 1 rad', 'trajectory_gen',
            'refused with the peak and the limit; reference unchanged', reaction, 'none',
            not results[0].successful and 'limits.angle' in results[0].reason and inside,
            f'reason: {results[0].reason[:90]!r}; {len(refs)} references after, all inside'))
    finally:
        g.stop()
        probe.close()
    # Past the scanned horizon: a chirp whose speed outgrows limits.velocity_max at ~3 s.
    probe = Probe(watch=('reference', 'diagnostics'))
    g = graph.Graph()
    chirp = {'profile': 'chirp', 'mode': Mode.REALTIME, 'check_horizon': 1.0,
             'chirp.amplitude': 0.1, 'chirp.f0': 0.1, 'chirp.f1': 3.0, 'chirp.sweep_time': 6.0}
    try:
        g.start('trajectory', graph.node_command('trajectory', chirp), tmp / 'logs_chirp')
        start = probe.rx['reference'].first(0.0, lambda m: True, 20.0)
        if start is None:
            raise graph.GraphError('no reference:\n' + g.tail('trajectory'))
        hit = probe.rx['reference'].first(0.0, lambda m: m.limited != 0, 15.0)
        diag = None if hit is None else probe.diagnostic(hit[0], 'trajectory_gen', 'clipped',
                                                  3.0)
        refs = [m for _, m in probe.rx['reference'].since(0.0)]
    finally:
        g.stop()
        probe.close()
    clipped = [m for m in refs if m.limited]
    inside = all(LIMITS.reference_inside(m.angle, m.velocity, m.acceleration) for m in refs)
    t_first = None if hit is None else hit[0] - start[0]
    rows.append(FaultResult(
        'chirp outgrows limits.velocity_max past the scanned horizon', 'trajectory_gen',
        'clipped to the limits, LIMITED_* bits in each sample, /diagnostics WARN',
        None if diag is None else diag[0] - hit[0], 'the reference beyond the limits (clipped)',
        hit is not None and diag is not None and inside and len(clipped) > 0,
        f'first clipped sample {t_first if t_first is None else round(t_first, 2)} s into the '
        f'run; {len(clipped)} of {len(refs)} clipped, all inside the limits: {inside}; '
        'reaction = first clipped sample -> WARN (1 s summary)'))
    return rows


# -------------------------------------------------------------------------- recorder
def _mcap_complete(bag: Path) -> bool:
    """metadata.yaml present and the MCAP file has its summary (footer)."""
    from mcap.reader import make_reader

    files = list(bag.glob('*.mcap'))
    if not bagio.has_metadata(bag) or not files:
        return False
    with files[0].open('rb') as stream:
        return make_reader(stream).get_summary() is not None


def _lockstep(tmp: Path, name: str, duration: float, recorder_rlimit: int | None = None
              ) -> tuple[graph.Graph, Path]:
    bag = tmp / name
    g = graph.start_lockstep('vdc', duration, tmp / f'logs_{name}', bag)
    if recorder_rlimit is not None:
        # Restart the recorder under a file-size limit (the disk is "full" past it).
        g.processes['recorder'].kill()
        g.processes['recorder'].wait()
        cmd = graph.node_command('recorder', {'output': str(bag) + '_full'}, use_sim_time=True)
        limit = recorder_rlimit
        log = (tmp / f'logs_{name}' / 'recorder.log').open('wb')
        g.processes['recorder'] = subprocess.Popen(
            cmd, stdout=log, stderr=subprocess.STDOUT,
            preexec_fn=lambda: resource.setrlimit(resource.RLIMIT_FSIZE, (limit, limit)))
        bag = Path(str(bag) + '_full')
    return g, bag


def _wait_log(g: graph.Graph, name: str, words: str, timeout: float) -> None:
    """Wait until the log of process ``name`` contains ``words``."""
    deadline = time.monotonic() + timeout
    while words not in g.logs[name].read_text(errors='replace'):
        if time.monotonic() > deadline:
            raise graph.GraphError(f'{name}: no {words!r} in {timeout:g} s:\n' + g.tail(name))
        time.sleep(0.05)




def recorder_faults(tmp: Path) -> list[FaultResult]:
    """Signals, SIGKILL and recovery, an unwritable bag, a full disk, a gap in a stream."""
    rows = []
    # SIGINT / SIGTERM mid-run: the bag is finalised.
    for sig in (signal.SIGINT, signal.SIGTERM):
        g, bag = _lockstep(tmp, f'sig{sig.value}', 30.0)
        try:
            _wait_log(g, 'plant', 'starting lock-step run', 60.0)
            time.sleep(2.0)
            t0 = time.monotonic()
            g.processes['recorder'].send_signal(sig)
            code = g.processes['recorder'].wait(timeout=20.0)
            elapsed = time.monotonic() - t0
        finally:
            g.stop()
        complete = _mcap_complete(bag)
        counts = bagio.topic_counts(bag) if complete else {}
        rows.append(FaultResult(
            f'{sig.name} to the recorder mid-run', 'recorder',
            'bag finalised: metadata.yaml and MCAP summary written', elapsed, 'none',
            code == 0 and complete and counts.get('/encoder', 0) > 0,
            f'exit {code}, complete {complete}, {counts.get("/encoder", 0)} encoder msgs'))
    # SIGKILL at a random moment, then recover.
    rng = random.Random(os.getpid())
    delay = rng.uniform(1.0, 4.0)
    probe = Probe(watch=('encoder',))
    g, bag = _lockstep(tmp, 'sigkill', 30.0)
    try:
        if probe.rx['encoder'].first(0.0, lambda m: True, 60.0) is None:
            raise graph.GraphError('lock-step graph did not start:\n' + g.tail('plant'))
        time.sleep(delay)
        g.processes['recorder'].send_signal(signal.SIGKILL)
        t_kill = time.monotonic()
        g.processes['recorder'].wait(timeout=5.0)
        seen = [bagio.stamp_ns(m) for t, m in probe.rx['encoder'].since(0.0) if t <= t_kill]
    finally:
        g.stop()
        probe.close()
    t0 = time.monotonic()
    result = recover.recover(bag)
    elapsed = time.monotonic() - t0
    recovered = result.counts.get('/encoder', 0)
    readable = bagio.has_metadata(bag) and bagio.topic_counts(bag).get('/encoder') == recovered
    last_stamp = max((bagio.stamp_ns(m) for _, m in bagio.topic_messages(bag, 'encoder')),
                     default=0)
    published = max(seen, default=0)
    lost_s = max(0.0, (published - last_stamp) / 1e9)
    rows.append(FaultResult(
        f'SIGKILL to the recorder {delay:.1f} s into a run (random)', 'recorder',
        'python -m vdc_bags.recover rebuilt metadata.yaml and the MCAP summary', elapsed,
        f'last {lost_s:.3f} s of simulated time ({int(round(lost_s * 1e3))} ticks) unflushed',
        readable and recovered > 0 and lost_s <= LIMITS.flush_period + 0.1,
        f'recovered {result.total} msgs, {recovered} on /encoder up to t = '
        f'{last_stamp / 1e9:.3f} s; published before the kill up to t = {published / 1e9:.3f} '
        f's (flush_period {LIMITS.flush_period:g} s wall, simulated time runs at ~0.3x)'))
    # A bag that cannot be created.
    blocker = tmp / 'not_a_dir'
    blocker.write_text('x')
    code, elapsed, out = start_refusal('recorder', {'output': str(blocker / 'bag')}, None, tmp)
    rows.append(FaultResult(
        'bags/ unwritable (parent is a file)', 'recorder', f'refused at start-up, exit {code}',
        elapsed, 'nothing recorded (said at once)', code == 3 and 'cannot create bag' in out
        and 'Traceback' not in out, fatal_line(out)))
    # Disk full mid-run: RLIMIT_FSIZE makes writes past 3 MB fail with EFBIG.
    g, bag = _lockstep(tmp, 'full', 8.0, recorder_rlimit=3_000_000)
    try:
        code = g.wait('recorder', timeout=120.0)
        exited = time.time()
        plant_code = g.wait('plant', timeout=180.0)
        log = g.logs['recorder'].read_text(errors='replace')
    finally:
        g.stop()
    error_time = next((float(line.split('] [', 1)[1].split(']', 1)[0])
                       for line in log.splitlines() if line.startswith('[ERROR] [')), None)
    elapsed = None if error_time is None else exited - error_time
    rec = recover.recover(bag)
    rows.append(FaultResult(
        'disk full mid-run (3 MB file-size limit)', 'recorder',
        f'error naming the cause and the recover command, exit {code}; graph ran to the end',
        elapsed, f'messages after the limit; {rec.total} before it recovered',
        code == 1 and 'File too large' in log and 'vdc_bags.recover' in log
        and plant_code == 0 and rec.total > 0,
        f'write error logged -> recorder exited {ms(elapsed)}; plant exit {plant_code}'))
    # A gap in a stream with a known rate.
    probe = Probe(watch=())
    g = graph.Graph()
    gap_bag = tmp / 'gap'
    try:
        g.start('recorder', graph.node_command('recorder', {'output': str(gap_bag)}),
                tmp / 'logs_gap')
        probe.wait_for_subscribers('encoder', timeout=30.0)
        from builtin_interfaces.msg import Time

        for k in range(2000):
            if 1000 <= k < 1100:
                continue  # 100 samples never sent
            stamp = Time(sec=100 + k // 1000, nanosec=(k % 1000) * 1_000_000)
            probe.publish('encoder', stamp, counts=k, angle=0.2)
            if k % 5 == 0:
                # About 1 kHz, the rate the stream claims. Sent as a 10 kHz burst, it tested
                # the recorder's throughput instead and lost samples under load.
                time.sleep(0.005)
        time.sleep(1.0)
    finally:
        g.stop()
        probe.close()
    import yaml

    report = yaml.safe_load((gap_bag / 'recording_report.yaml').read_text())
    enc = report['topics'].get('/encoder', {})
    rows.append(FaultResult(
        '100 encoder samples missing from a 1 kHz stream', 'recorder',
        'expected-vs-received in recording_report.yaml and /diagnostics', None,
        'the 100 samples (reported)', enc.get('missing') == 100 and enc.get('gaps') == 1,
        f'received {enc.get("received")}, expected {enc.get("expected")}, missing '
        f'{enc.get("missing")}, gaps {enc.get("gaps")}'))
    return rows


# ------------------------------------------------------------------------ parameters
def parameter_faults(tmp: Path) -> list[FaultResult]:
    """Bad values in a YAML parameter file: each node stops with a named, ranged message."""
    rows = []
    cases = (
        ('controller', 'negative gain: pid.kp: -1.0 (YAML)',
         'vdc_controller:\n  ros__parameters:\n    pid:\n      kp: -1.0\n',
         ('pid.kp', 'must be finite and >= 0')),
        ('controller', 'Gamma outside (0, 2): bsi.gamma: [0.02, 2.5, 0.02]',
         'vdc_controller:\n  ros__parameters:\n    bsi:\n      gamma: [0.02, 2.5, 0.02]\n',
         ('bsi.gamma[1]', 'must lie in (0, 2)')),
        ('controller', 'bounds exclude the initial estimate: bsi.theta_b0[2] = 0.05',
         'vdc_controller:\n  ros__parameters:\n    bsi:\n      theta_b0: [0.05, 0.25, 0.05]\n',
         ('bsi.theta_b0[2]', 'outside its bounds')),
        ('controller', 'wrong type: vdc.lam: fast',
         'vdc_controller:\n  ros__parameters:\n    vdc:\n      lam: fast\n',
         ('vdc.lam', 'type')),
        ('plant', 'plant: bulk_modulus: -1.0 (YAML)',
         'hydraulic_plant_sim:\n  ros__parameters:\n    bulk_modulus: -1.0\n',
         ('bulk_modulus', '> 0')),
        ('controller', 'supervisor.stale_timeout: 0.0 (YAML)',
         'vdc_controller:\n  ros__parameters:\n    supervisor:\n      stale_timeout: 0.0\n',
         ('supervisor.stale_timeout', '(0, 1]')),
    )
    for node, label, text, words in cases:
        code, elapsed, out = start_refusal(node, None, text, tmp)
        rows.append(FaultResult(
            label, graph.NODES[node][1], f'refused at start-up, exit {code}', elapsed,
            'node not started', code == 2 and all(w in out for w in words)
            and 'Traceback' not in out, fatal_line(out)))
    return rows


GROUPS: dict[str, Callable[[Path], list[FaultResult]]] = {
    'controller': controller_faults,
    'controller_lockstep': controller_lockstep_faults,
    'plant': plant_faults,
    'graph': killed_controller,
    'trajectory': trajectory_faults,
    'recorder': recorder_faults,
    'parameters': parameter_faults,
}


def format_table(rows: Sequence[FaultResult]) -> str:
    """The fault table in markdown."""
    lines = ['| # | fault injected | node | reaction | reaction time | lost | pass |',
             '|---|---|---|---|---|---|---|']
    for i, r in enumerate(rows, 1):
        when = '-' if r.reaction_time is None else (
            ms(r.reaction_time) if r.reaction_time < 1.0 else f'{r.reaction_time:.2f} s')
        lines.append(f'| {i} | {r.fault} | {r.node} | {r.reaction} | {when} | {r.lost} | '
                     f'{"yes" if r.passed else "**NO**"} |')
    return '\n'.join(lines)


def format_details(rows: Sequence[FaultResult]) -> str:
    """One line of measured detail per row."""
    return '\n'.join(f'{i}. {r.detail}' for i, r in enumerate(rows, 1))


def update_doc(path: Path, table: str) -> None:
    """Replace the text between the fault-table markers of ``path``."""
    text = path.read_text()
    if BEGIN not in text or END not in text:
        raise ValueError(f'{path}: markers {BEGIN} / {END} missing')
    head, rest = text.split(BEGIN, 1)
    _, tail = rest.split(END, 1)
    path.write_text(f'{head}{BEGIN}\n{table}\n{END}{tail}')


def run(groups: Sequence[str], tmp: Path, progress: Callable[[str], None] | None = None
        ) -> list[FaultResult]:
    """Run the named groups in order; their rows."""
    rows: list[FaultResult] = []
    for name in groups:
        start = time.monotonic()
        if progress is not None:
            progress(f'[faults] {name} ...')
        group_rows = GROUPS[name](tmp / name)
        rows += group_rows
        if progress is not None:
            passed = sum(r.passed for r in group_rows)
            progress(f'[faults] {name}: {passed}/{len(group_rows)} passed '
                     f'({time.monotonic() - start:.0f} s)')
    return rows


def main(argv: Sequence[str] | None = None) -> int:
    """``python -m vdc_testing.faults [--only GROUP ...] [--doc docs/faults.md]``."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--only', nargs='*', choices=list(GROUPS), default=list(GROUPS))
    parser.add_argument('--doc', type=Path, default=None,
                        help='rewrite the fault table between the markers of this file '
                        f'({FAULTS_DOC} in make faults)')
    parser.add_argument('--out', type=Path, default=None, help='also write the table here')
    args = parser.parse_args(argv)
    with tempfile.TemporaryDirectory(prefix='faults_') as tmp:
        for name in args.only:
            (Path(tmp) / name).mkdir()
        rows = run(args.only, Path(tmp), progress=lambda s: print(s, flush=True))
    table = format_table(rows)
    details = format_details(rows)
    print(table + '\n\nMeasured:\n' + details)
    block = (f'{table}\n\nMeasured ({time.strftime("%Y-%m-%d")}, `make faults`):\n\n'
             f'{details}')
    if args.doc is not None:
        update_doc(args.doc, block)
    if args.out is not None:
        args.out.write_text(block + '\n')
    return 0 if all(r.passed for r in rows) else 1


if __name__ == '__main__':
    sys.exit(main())
