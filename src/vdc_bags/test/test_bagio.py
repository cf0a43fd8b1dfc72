"""Reading runs back: the status's terms by name, and bags recorded before the terms."""

import math
from pathlib import Path

import numpy as np
import pytest
from rosbags.rosbag2 import StoragePlugin, Writer
from rosbags.typesys import Stores, get_types_from_msg, get_typestore

from vdc_bags import bagio, synthetic
from vdc_common.runlog import RunLog

OLD_STATUS = Path(__file__).parent / 'data' / 'ControllerStatus_before_terms.msg'


def ramp_log(n: int = 50) -> RunLog:
    t = np.arange(n) * 1e-3
    return RunLog.from_mapping({
        't': t, 'theta_d': 0.2 + t, 'theta': 0.2 + 0.9 * t, 'omega_d': np.ones(n), 'u': t,
        'u_d': 2 * t, 'saturated': np.zeros(n), 'theta_b1': 0.1 + t, 'theta_b2': np.ones(n),
        'theta_b3': -0.1 - t, 'p_a': np.full(n, 5e6), 'p_b': np.full(n, 4e6),
        'p_s': np.full(n, 1e7), 'omega_est': np.full(n, 0.5)})


@pytest.mark.parametrize('law', ['vdc_bsi', 'pid'])
def test_terms_are_read_by_name(tmp_path, law):
    log = ramp_log()
    bag = synthetic.write_run(log, tmp_path / law, law=law)
    back = bagio.read_run(bag)
    if law == 'pid':  # no theta_b terms in a PID status: NaN
        assert all(np.all(np.isnan(back[f'theta_b{i}'])) for i in (1, 2, 3))
    else:
        for i in (1, 2, 3):
            np.testing.assert_array_equal(back[f'theta_b{i}'], log[f'theta_b{i}'])
    np.testing.assert_array_equal(back.u_d, log.u_d)
    status = [m for _, m in bagio.topic_messages(bag, 'controller_status')]
    assert status[0].law == law and len(status[0].term_names) == len(status[0].term_values)


def write_old_bag(path: Path, log: RunLog) -> Path:
    """A bag as the controller wrote it before ControllerStatus had terms (theta_b[3])."""
    store = get_typestore(Stores.ROS2_JAZZY)
    store.register(get_types_from_msg(OLD_STATUS.read_text(),
                                      'vdc_interfaces/msg/ControllerStatus'))
    ns = store.types
    status_cls = ns['vdc_interfaces/msg/ControllerStatus']
    writer = Writer(path, version=9, storage_plugin=StoragePlugin.MCAP)
    writer.open()
    conn = writer.add_connection('/controller_status', status_cls.__msgtype__,
                                 typestore=store)
    nan = math.nan
    for i in range(len(log)):
        stamp = int(round(float(log.t[i]) * 1e9))
        header = ns['std_msgs/msg/Header'](stamp=ns['builtin_interfaces/msg/Time'](
            sec=stamp // 10**9, nanosec=stamp % 10**9), frame_id='')
        msg = status_cls(
            header=header, law=2, bsi_placement=2, tick=i, faults=0, law_held=False,
            rejected_inputs=0, stale_events=0, reference_angle=float(log.theta_d[i]),
            measured_angle=float(log.theta[i]),
            error=float(log.theta_d[i] - log.theta[i]), velocity_estimate=0.5,
            required_velocity=nan, required_acceleration=nan, required_torque=nan,
            required_force=nan, pressure_force=nan, required_force_rate=nan,
            flow_function=nan, valve_inverse_feasible=True, p_term=nan, i_term=nan,
            d_term=nan, command_before_inverse=float(log.u_d[i]), command=float(log.u[i]),
            saturated=False,
            theta_b=np.array([log.theta_b1[i], log.theta_b2[i], log.theta_b3[i]]),
            backlash_offset=0.0, estimates=np.full(11, nan), period=1e-3, jitter=0.0,
            latency=0.0)
        writer.write(conn, stamp, store.serialize_cdr(msg, msg.__msgtype__))
    writer.close()
    return path


def test_a_bag_recorded_before_the_terms_is_read_too(tmp_path):
    log = ramp_log()
    back = bagio.read_run(write_old_bag(tmp_path / 'old', log))
    assert len(back) == len(log)
    for name in ('theta_d', 'theta', 'u', 'u_d', 'theta_b1', 'theta_b2', 'theta_b3',
                 'omega_est'):
        np.testing.assert_array_equal(back[name], log[name], err_msg=name)
    assert np.all(np.isnan(back.p_a))  # no pressures topic in this bag
