"""Parameters as a ROS user types and reads them, on real node processes over real DDS.

* Integers for float parameters (``-p sim.duration:=2``, ``duration:=120`` from the launch
  file, an all-integer list for a double array) are accepted as floats, at start-up and at
  run time (``set_parameters``); a string for a float is still refused with the named
  error.
* Every parameter of every node has a description with its unit in brackets, and every
  numeric parameter with a known valid range carries it (``FloatingPointRange`` /
  ``IntegerRange``) as ``ros2 param describe`` shows it (the ``describe_parameters``
  service).
"""

import math
import os
import re
import subprocess
import time
from pathlib import Path

import pytest

if not os.environ.get('CI'):
    pytest.importorskip('rclpy', reason='needs ROS 2: run through make test')

from rcl_interfaces.msg import ParameterType  # noqa: E402
from rcl_interfaces.srv import (  # noqa: E402
    DescribeParameters,
    GetParameters,
    ListParameters,
)

from vdc_bags import bagio  # noqa: E402
from vdc_bringup import graph  # noqa: E402
from vdc_common.modes import Mode  # noqa: E402
from vdc_testing.ports import session_port  # noqa: E402
from vdc_testing.probe_node import Probe  # noqa: E402

pytestmark = pytest.mark.ros
UNIT = re.compile(r'\[[^\]]+\]')
#: rclpy's own parameters of every node, described by rclpy.
RCLPY_OWN = ('use_sim_time', 'start_type_description_service')
RHO = [2000, 10000, 200, 10000, 0, 0, 0, 0, 0, 0, 0]  # controller.yaml's, as integers


@pytest.fixture(scope='module')
def int_bag(tmp_path_factory):
    """A lock-step run whose durations (and a double array) were given as integers."""
    tmp = tmp_path_factory.mktemp('int_params')
    bag = tmp / 'bag'
    g = graph.Graph()
    try:
        g.start('recorder', graph.node_command('recorder', {'output': str(bag)},
                                               use_sim_time=True), tmp / 'logs')
        g.start('controller', graph.node_command(
            'controller', {'law': 'vdc_adaptive', 'adaptation.rho': RHO},
            use_sim_time=True), tmp / 'logs')
        g.start('trajectory', graph.node_command('trajectory', {'duration': 2},
                                                 use_sim_time=True), tmp / 'logs')
        g.start('plant', graph.node_command('plant', {
            'sim.duration': 2, 'sim.required_subscribers': graph.required_subscribers(True)}),
            tmp / 'logs')
        assert '-p' in g.processes['plant'].args and 'sim.duration:=2' in \
            g.processes['plant'].args, g.processes['plant'].args
        assert g.wait('plant', timeout=graph.RUN_TIMEOUT) == 0, g.tail('plant', 40)
    finally:
        codes = g.stop()
    assert all(code == 0 for code in codes.values()), (codes, {
        n: g.tail(n, 40) for n, c in codes.items() if c != 0})
    return bag


def test_integer_durations_run_a_lock_step_graph(int_bag):
    for topic in ('encoder', 'reference', 'valve_command'):
        stamps = [m.header.stamp.sec * 10**9 + m.header.stamp.nanosec
                  for _, m in bagio.topic_messages(int_bag, topic)]
        assert stamps == [k * 1_000_000 for k in range(2000)], topic


def start_refused(node: str, params: dict) -> tuple[int, str]:
    result = subprocess.run(graph.node_command(node, params), capture_output=True, text=True,
                            timeout=60)
    return result.returncode, result.stdout + result.stderr


@pytest.mark.parametrize('node, name', [('plant', 'sim.duration'),
                                        ('trajectory', 'duration'),
                                        ('controller', 'pid.kp')])
def test_a_string_for_a_float_is_still_refused_by_name(node, name):
    code, out = start_refused(node, {name: 'fast'})
    assert code == 2, out
    assert (f"invalid parameter: parameter {name}: Trying to set parameter '{name}' to "
            f"'fast' of type 'STRING', expecting type 'DOUBLE'") in out, out
    assert 'Traceback' not in out, out


def get_values(probe: Probe, node: str, names: list[str]) -> list:
    response = probe.call(GetParameters, f'{node}/get_parameters',
                          GetParameters.Request(names=names))
    return list(response.values)


def test_run_time_set_parameters_accepts_an_integer_for_a_float():
    probe = Probe(watch=())
    g = graph.Graph()
    tmp = Path(os.environ.get('TMPDIR', '/tmp'))
    try:
        g.start('controller', graph.node_command('controller', {'mode': Mode.REALTIME}),
                tmp / f'logs_int_set_{os.getpid()}')
        results = probe.set_parameters('/vdc_controller', {'pid.kp': 6}, timeout=30.0)
        assert results[0].successful, results[0].reason
        value = get_values(probe, '/vdc_controller', ['pid.kp'])[0]
        assert value.type == ParameterType.PARAMETER_DOUBLE and value.double_value == 6.0
        # An all-integer list for a double array, and a bad int still named and refused.
        assert probe.set_parameters('/vdc_controller', {'adaptation.rho': RHO})[0].successful
        rho = get_values(probe, '/vdc_controller', ['adaptation.rho'])[0]
        assert rho.type == ParameterType.PARAMETER_DOUBLE_ARRAY
        assert list(rho.double_array_value) == [float(v) for v in RHO]
        bad = probe.set_parameters('/vdc_controller', {'pid.kp': -1})[0]
        assert not bad.successful and bad.reason == 'pid.kp = -1.0: must be finite and >= 0'
        text = probe.set_parameters('/vdc_controller', {'pid.kp': 'fast'})[0]
        assert not text.successful and 'type' in text.reason, text.reason
        # The refusals of the fault table keep their own message, not rcl's range text.
        bad = probe.set_parameters('/vdc_controller', {'supervisor.stale_timeout': 2.0})[0]
        assert bad.reason == 'supervisor.stale_timeout = 2.0: must lie in (0, 1] s'
    finally:
        g.stop()
        probe.close()


# ------------------------------------------------------------------------ descriptors
#: Numeric parameters whose range the validation states, with the range ROS must show
#: (closed: a ROS range includes its ends; open ends are in additional_constraints).
KNOWN_RANGES = {
    '/vdc_controller': {'pid.kp': (0.0, math.inf), 'pid.u_max': (0.0, math.inf),
                        'vdc.gma_sigma': (0.0, 1.0), 'vdc.lam': (0.0, math.inf),
                        'supervisor.stale_timeout': (0.0, 1.0),
                        'bsi.m_min': (0.0, math.inf), 'valve.c_p1': (0.0, math.inf),
                        'control_period': (0.0, 0.1)},
    '/hydraulic_plant_sim': {'bulk_modulus': (0.0, math.inf),
                             'sim.command_timeout': (0.0, 1.0), 'sim.duration': (0.0, math.inf),
                             'encoder_counts_per_rev': (1, 2**63 - 1),
                             'noise_seed': (0, 2**63 - 1)},
    '/trajectory_gen': {'limits.velocity_max': (0.0, math.inf), 'lookahead': (0, 2**63 - 1),
                        'sine.frequency': (0.0, math.inf)},
    '/hardware_bridge': {'target_port': (1, 65535), 'local_port': (1, 65535),
                         'late_after': (0.0, 1.0), 'safety.voltage_limit': (0.0, 10.0),
                         'calibration.counts_per_rev': (1, 2**24)},
    '/recorder': {'flush_period': (0.0, 60.0), 'discovery_period': (0.0, math.inf)},
    '/replay': {'rate': (0.0, math.inf), 'start_offset': (0.0, math.inf)},
}

#: Numeric parameters with no range of their own: angles and offsets, or limits bounded
#: only by another parameter (angle_min < angle_max, c_r0 <= c_max).
UNBOUNDED = {
    '/vdc_controller': {'model.hanging_angle', 'motion_bsi.c_l0', 'motion_bsi.c_r0',
                        'supervisor.angle_max', 'supervisor.angle_min',
                        'supervisor.pressure_max', 'supervisor.pressure_min'},
    '/hydraulic_plant_sim': {'sim.initial_angle'},
    '/trajectory_gen': {'chirp.bias', 'limits.angle_max', 'limits.angle_min', 'multisine.bias',
                        'sine.bias', 'sine.phase', 'smooth_step.final', 'smooth_step.initial',
                        'step.final', 'step.initial'},
    '/hardware_bridge': {'calibration.zero_offset', 'safety.angle_max', 'safety.angle_min'},
    '/replay': {'wait_for_subscribers'},
}
#: The parameter files' sources, as the descriptions must carry them.
SOURCES = {
    '/vdc_controller': {'pid.kp': 'Table 4.1', 'valve.area_a': 'Table B.3',
                        'control_period': 'thesis 4.1'},
    '/hydraulic_plant_sim': {'bulk_modulus': 'Table B.3', 'spool_bandwidth_hz': 'datasheet',
                             'sim.duration': 'thesis 4.4.2'},
    '/trajectory_gen': {'sine.amplitude': 'thesis (4.9)', 'limits.velocity_max': 'estimate'},
    '/hardware_bridge': {'calibration.a_scale': 'datasheet Trafag NAH 8253'},
}


def describe_all(probe: Probe, node: str) -> dict:
    names = probe.call(ListParameters, f'{node}/list_parameters', ListParameters.Request(),
                       timeout=30.0).result.names
    described = probe.call(DescribeParameters, f'{node}/describe_parameters',
                           DescribeParameters.Request(names=list(names))).descriptors
    return dict(zip(names, described, strict=True))


def test_every_parameter_of_every_node_is_described_with_unit_and_range(int_bag, tmp_path):
    g = graph.Graph()
    probe = Probe(watch=())
    port = session_port(112)
    try:
        realtime = {'mode': Mode.REALTIME}
        g.start('controller', graph.node_command('controller', realtime), tmp_path)
        g.start('plant', graph.node_command('plant', realtime), tmp_path)
        g.start('trajectory', graph.node_command('trajectory', realtime), tmp_path)
        g.start('bridge', graph.node_command('bridge', {**realtime, 'local_port': port,
                                                        'target_port': port + 1}), tmp_path)
        g.start('recorder', graph.node_command('recorder', {'output': str(tmp_path / 'bag')}),
                tmp_path)
        g.start('replay', graph.node_command('replay', {'bag': str(int_bag),
                                                        'wait_for_subscribers': 99}), tmp_path)
        time.sleep(1.0)
        problems = []
        for node, expected in KNOWN_RANGES.items():
            descriptors = describe_all(probe, node)
            assert len(descriptors) > len(expected), (node, sorted(descriptors))
            for name, d in descriptors.items():
                if name in RCLPY_OWN:
                    continue
                if not UNIT.search(d.description):
                    problems.append(f'{node} {name}: no unit in {d.description!r}')
            for name, (lo, hi) in expected.items():
                d = descriptors[name]
                if d.type == ParameterType.PARAMETER_INTEGER:
                    got = [(r.from_value, r.to_value) for r in d.integer_range]
                else:
                    got = [(r.from_value, r.to_value) for r in d.floating_point_range]
                if got != [(lo, hi)]:
                    problems.append(f'{node} {name}: range {got}, expected {[(lo, hi)]}')
            unranged = {n for n, d in descriptors.items() if d.type in (
                ParameterType.PARAMETER_DOUBLE, ParameterType.PARAMETER_INTEGER)
                and not (d.floating_point_range or d.integer_range)}
            if unranged - UNBOUNDED.get(node, set()):
                problems.append(f'{node}: numeric without a range: '
                                f'{sorted(unranged - UNBOUNDED.get(node, set()))}')
            for name, words in SOURCES.get(node, {}).items():
                if words not in descriptors[name].description:
                    problems.append(f'{node} {name}: no {words!r} in '
                                    f'{descriptors[name].description!r}')
            if node == '/vdc_controller':
                assert descriptors['pid.kp'].additional_constraints == \
                    'must be finite and >= 0'
            # ros2 param dump: every parameter has a value (one without makes rclpy answer
            # the whole get_parameters request with nothing).
            values = probe.call(GetParameters, f'{node}/get_parameters',
                                GetParameters.Request(names=list(descriptors))).values
            if len(values) != len(descriptors):
                problems.append(f'{node}: get_parameters of all {len(descriptors)} names '
                                f'returned {len(values)} values')
            unset = [n for n, v in zip(descriptors, values, strict=False)
                     if v.type == ParameterType.PARAMETER_NOT_SET]
            if unset:
                problems.append(f'{node}: parameters without a value: {unset}')
        assert not problems, '\n'.join(problems)
    finally:
        probe.close()
        g.stop()
