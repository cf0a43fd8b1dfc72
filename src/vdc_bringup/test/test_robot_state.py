"""The arm in standard tools, over real processes and real DDS: ``joint_states`` next to
``encoder`` (same stamp, the encoder's angle) from the plant and from the bridge, the latched
``robot_description`` (a subscriber that joins late gets it), and ``bag_tf`` on a bag the
recorder wrote.
"""

import math
import os
import time

import pytest

if not os.environ.get('CI'):
    pytest.importorskip('rclpy', reason='needs ROS 2: run through make test')

from sensor_msgs.msg import JointState  # noqa: E402
from std_msgs.msg import String  # noqa: E402

from vdc_bags import bagio, tf_bag  # noqa: E402
from vdc_bringup import graph  # noqa: E402
from vdc_common.modes import Mode  # noqa: E402
from vdc_description import SHAFT_JOINT, read_urdf  # noqa: E402
from vdc_ros_common import topics  # noqa: E402
from vdc_ros_common.robot_state import DESCRIPTION_QOS  # noqa: E402
from vdc_testing.ports import session_pair  # noqa: E402
from vdc_testing.probe_node import Probe, Received  # noqa: E402

pytestmark = pytest.mark.ros
DURATION = 1.0
TICKS = 1000


def assert_joint_states_follow_the_encoder(bag, velocity):
    """One JointState per encoder message: the same stamp, position = the encoder's angle."""
    encoders = bagio.topic_messages(bag, 'encoder')
    joints = bagio.topic_messages(bag, 'joint_states')
    assert len(encoders) == len(joints) == TICKS
    for (_, enc), (_, js) in zip(encoders, joints, strict=True):
        assert bagio.stamp_ns(js) == bagio.stamp_ns(enc)
        assert list(js.name) == [SHAFT_JOINT]
        assert list(js.position) == [enc.angle]
        assert len(js.velocity) == len(js.effort) == (1 if velocity else 0)
    [(_, description)] = bagio.topic_messages(bag, 'robot_description')
    assert description.data == read_urdf()


def test_lockstep_plant_publishes_joint_states_and_its_urdf(tmp_path):
    bag = tmp_path / 'bag'
    g = graph.start_lockstep('vdc_bsi', DURATION, tmp_path / 'logs', bag)
    try:
        assert g.supervise('plant', timeout=graph.RUN_TIMEOUT) == 0, g.tail('plant')
    finally:
        codes = g.stop()
    assert all(c == 0 for c in codes.values()), codes
    assert_joint_states_follow_the_encoder(bag, velocity=True)
    joints = bagio.topic_messages(bag, 'joint_states')
    assert all(math.isfinite(js.velocity[0]) and math.isfinite(js.effort[0])
               for _, js in joints)
    assert max(abs(js.velocity[0]) for _, js in joints) > 0.0  # the arm moves
    # The recorded bag, given /tf offline: one transform per joint state.
    report = tf_bag.write_tf_bag(bag, tmp_path / 'tf')
    assert (report.source, report.tf, report.urdf_from_bag) == ('/joint_states', TICKS, True)


def test_lockstep_bridge_publishes_joint_states_without_velocity_and_effort(tmp_path):
    bag = tmp_path / 'bag'
    g = graph.start_bridge('vdc_bsi', DURATION, tmp_path / 'logs', bag, ports=session_pair(110))
    try:
        assert g.supervise('emulator', timeout=graph.RUN_TIMEOUT) == 0, g.tail('emulator')
        time.sleep(1.0)  # the last samples reach the recorder
    finally:
        g.stop()
    assert_joint_states_follow_the_encoder(bag, velocity=False)


def wait_for(received: Received, count: int, timeout: float) -> list:
    """The messages ``received`` holds once it has ``count`` of them (or at ``timeout``)."""
    deadline = time.monotonic() + timeout
    while len(received.since(0.0)) < count and time.monotonic() < deadline:
        time.sleep(0.05)
    return [m for _, m in received.since(0.0)]


def test_realtime_plant_latched_description_reaches_a_late_subscriber(tmp_path):
    custom = tmp_path / 'arm.urdf'
    custom.write_text(read_urdf().replace('<robot name="hydraulic_arm">',
                                          '<robot name="hydraulic_arm_test">'))
    g = graph.Graph()
    probe = None
    try:
        g.start('plant', graph.node_command('plant', {
            'mode': Mode.REALTIME, 'sim.duration': 30.0,
            'sim.required_subscribers': ['encoder=1'],  # the probe's: no controller here
            'robot_description_file': str(custom)}), tmp_path)
        probe = Probe(watch=('encoder',))
        joint_states, description_rx = Received(), Received()
        probe.node.create_subscription(JointState, 'joint_states', joint_states.add,
                                       topics.DATA_QOS)
        assert wait_for(joint_states, 500, timeout=60.0), g.tail('plant')
        # Joins seconds after the plant published its one description: still gets it.
        probe.node.create_subscription(String, 'robot_description', description_rx.add,
                                       DESCRIPTION_QOS)
        [description] = wait_for(description_rx, 1, timeout=10.0)
        assert description.data == custom.read_text()
        encoders = {bagio.stamp_ns(m): m.angle for _, m in probe.rx['encoder'].since(0.0)}
        joints = [m for _, m in joint_states.since(0.0)]
        matched = [js for js in joints if bagio.stamp_ns(js) in encoders]
        assert len(matched) > 0.9 * len(joints)
        assert all(js.position[0] == encoders[bagio.stamp_ns(js)] for js in matched)
        assert g.processes['plant'].poll() is None
    finally:
        if probe is not None:
            probe.close()
        g.stop()


def test_an_unreadable_urdf_stops_the_plant_with_exit_code_3(tmp_path):
    g = graph.Graph()
    try:
        g.start('plant', graph.node_command('plant', {
            'mode': Mode.REALTIME, 'robot_description_file': str(tmp_path / 'missing.urdf')}),
            tmp_path)
        assert g.processes['plant'].wait(timeout=60.0) == 3
        assert 'missing.urdf' in g.tail('plant')
    finally:
        g.stop()
