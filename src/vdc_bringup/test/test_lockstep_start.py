"""The lock-step start over real processes and DDS (issue 13, defects 2 and 3).

* The plant starts tick 0 for the controller and the trajectory, not for whichever
  subscribers came first: with an echo on encoder and pressures up before anything else
  and the controller started 5 s after the plant, the run completes (it used to send tick
  0 once, to nobody, and wait forever).
* An unanswered tick is sent again, byte for byte; the run goes on as if it had been
  answered the first time.
* The recorder counts expected messages from the run's start (``run_start``, latched by
  the plant): a recorder started late reports what it missed; a graph started with the
  recorder records tick 0 onwards with nothing missing.

Needs the built workspace and the ROS environment (``make test`` provides both).
"""

import os
import re
import threading
import time
from pathlib import Path

import pytest
import yaml

if not os.environ.get('CI'):
    # Outside CI, a checkout without ROS skips these; in CI a missing ROS is a failure.
    pytest.importorskip('rclpy', reason='needs ROS 2: run through make test')

import rclpy  # noqa: E402
from rclpy.executors import SingleThreadedExecutor  # noqa: E402
from rclpy.serialization import serialize_message  # noqa: E402

from vdc_bags import bagio  # noqa: E402
from vdc_bringup import graph  # noqa: E402
from vdc_interfaces.msg import (  # noqa: E402
    ChamberPressures,
    Encoder,
    Reference,
    ValveCommand,
)
from vdc_ros_common import topics  # noqa: E402

pytestmark = pytest.mark.ros
PERIOD_NS = 1_000_000


def stamp_ns(msg) -> int:
    return msg.header.stamp.sec * 10**9 + msg.header.stamp.nanosec


class Listener:
    """An rclpy node in its own context (like ``ros2 topic echo``), spun by a thread."""

    def __init__(self, name: str) -> None:
        self.context = rclpy.Context()
        rclpy.init(context=self.context)
        self.node = rclpy.create_node(name, context=self.context)
        self.lock = threading.Lock()
        self.rx: dict[str, list] = {}
        self.executor = SingleThreadedExecutor(context=self.context)
        self.executor.add_node(self.node)
        self.thread = threading.Thread(target=self._spin, daemon=True)

    def listen(self, cls, topic: str, callback=None) -> None:
        self.rx[topic] = []

        def on_msg(msg) -> None:
            with self.lock:
                self.rx[topic].append(msg)
            if callback is not None:
                callback(msg)
        self.node.create_subscription(cls, topic, on_msg, topics.DATA_QOS)

    def start(self) -> 'Listener':
        self.thread.start()
        return self

    def _spin(self) -> None:
        try:
            self.executor.spin()
        except Exception:  # noqa: BLE001 - the context shut down under the executor
            pass

    def stamps(self, topic: str) -> list[int]:
        with self.lock:
            return [stamp_ns(m) for m in self.rx[topic]]

    def close(self) -> None:
        self.executor.shutdown(timeout_sec=1.0)
        self.node.destroy_node()
        rclpy.try_shutdown(context=self.context)
        self.thread.join(timeout=2.0)


def finish(g: graph.Graph, timeout: float = 600.0) -> str:
    """Wait for the plant to complete, stop the graph, return the plant's log.

    ``timeout`` guards against a run that hangs: a 12 s lock-step run with a recorder took
    150 s on a host 3.8x slower than this one (real-time factor 0.08).
    """
    try:
        code = g.wait('plant', timeout=timeout)
        assert code == 0, g.tail('plant', 40)
    finally:
        codes = g.stop()
    assert all(c == 0 for c in codes.values()), (codes, {
        n: g.tail(n, 40) for n, c in codes.items() if c != 0})
    return g.logs['plant'].read_text(errors='replace')


def test_an_echo_first_and_the_controller_5_s_late_still_runs(tmp_path):
    # The recipe: `ros2 topic echo` on encoder and pressures, then trajectory and
    # plant (plant.yaml's required_subscribers, -p sim.duration:=2.0), the controller 5 s
    # later. The echo alone satisfied the old subscriber counts.
    duration = 2.0
    echo = Listener('echo')
    echo.listen(Encoder, 'encoder')
    echo.listen(ChamberPressures, 'pressures')
    echo.start()
    logs = tmp_path / 'logs'
    g = graph.Graph()
    try:
        g.start('trajectory', graph.node_command(
            'trajectory', {'duration': duration}, use_sim_time=True), logs)
        g.start('plant', graph.node_command('plant', {'sim.duration': duration}), logs)
        # The plant is up and waits (however long its start took on this host); the
        # controller then comes 5 s late.
        assert g.wait_for_log('plant', 'waiting for: controller', timeout=300.0), \
            g.tail('plant')
        time.sleep(5.0)
        assert not echo.stamps('encoder') or echo.stamps('encoder') == [0], \
            'the plant ran without a controller'
        g.start('controller', graph.node_command('controller', {'law': 'vdc_bsi'},
                                                 use_sim_time=True), logs)
        log = finish(g)
    finally:
        g.stop()
        echo.close()
    ticks = int(duration * 1e3)
    assert f'run complete: {ticks} ticks' in log and ', 0 commands rejected' in log, log
    assert 'waiting for: controller' in log, log
    # Every tick reached the echo once, in order, plus one copy for each re-send the plant
    # logged: a tick the controller, still starting up (seen under CI load), did not answer
    # within 1 s is sent again, the same messages.
    resent = [int(k) for k in re.findall(r'unanswered for [0-9.]+ s: re-sending tick (\d+)', log)]
    expected = sorted([k * PERIOD_NS for k in range(ticks)] + [k * PERIOD_NS for k in resent])
    assert echo.stamps('encoder') == expected
    assert echo.stamps('pressures') == expected


class FlakyController(Listener):
    """Plays the controller: 0 V for every tick, but ignores the first copy of tick 0."""

    def __init__(self) -> None:
        super().__init__('flaky_controller')
        self.pub = self.node.create_publisher(ValveCommand, topics.VALVE_COMMAND,
                                              topics.DATA_QOS)
        self.refs: set[int] = set()
        self.samples: dict[int, int] = {}
        self.seen = 0
        self.listen(Reference, topics.REFERENCE, self.on_reference)
        self.listen(ChamberPressures, topics.PRESSURES)
        self.listen(Encoder, topics.ENCODER, self.on_encoder)

    def on_reference(self, msg) -> None:
        self.refs.add(stamp_ns(msg))

    def on_encoder(self, msg) -> None:
        stamp = stamp_ns(msg)
        self.seen += 1
        if self.seen == 1:
            return  # tick 0 lost on the way: no answer
        command = ValveCommand(voltage=0.0)
        command.header.stamp = msg.header.stamp
        self.pub.publish(command)
        if stamp == 5 * PERIOD_NS:
            self.pub.publish(command)  # a duplicate answer: must change nothing


def test_an_unanswered_tick_is_sent_again_unchanged(tmp_path):
    duration = 0.3
    ticks = int(duration * 1e3)
    fake = FlakyController().start()
    clock_rx = Listener('clock_watch')
    from rosgraph_msgs.msg import Clock
    clock_rx.rx['/clock'] = []
    clock_rx.node.create_subscription(
        Clock, '/clock', lambda m: clock_rx.rx['/clock'].append(m), topics.DATA_QOS)
    clock_rx.start()
    logs = tmp_path / 'logs'
    g = graph.Graph()
    try:
        g.start('trajectory', graph.node_command(
            'trajectory', {'duration': duration}, use_sim_time=True), logs)
        g.start('plant', graph.node_command('plant', {'sim.duration': duration}), logs)
        log = finish(g)
    finally:
        g.stop()
        fake.close()
        clock_rx.close()
    assert f'run complete: {ticks} ticks' in log and ', 0 commands rejected' in log, log
    assert 're-sending tick 0' in log, log
    # Tick 0 twice (the same bytes), then every tick once: the plant stood still meanwhile.
    encoders = fake.rx[topics.ENCODER]
    assert [stamp_ns(m) for m in encoders] == [0] + [k * PERIOD_NS for k in range(ticks)]
    assert serialize_message(encoders[0]) == serialize_message(encoders[1])
    clocks = [m.clock.sec * 10**9 + m.clock.nanosec for m in clock_rx.rx['/clock']]
    assert clocks == [0] + [k * PERIOD_NS for k in range(ticks)]
    # The trajectory answered the repeated /clock 0 with the references of that tick.
    assert 0 in fake.refs and (ticks - 1) * PERIOD_NS in fake.refs
    # 0 V from rest: the arm stays where it is whatever the re-send; the samples equal a
    # run without one (the plant model with 0 V per tick).
    from hydraulic_plant_sim import HydraulicPlant
    from vdc_experiments import config

    plant = HydraulicPlant(config.plant_params(), theta0=config.plant_initial_angle(),
                           period=1e-3)
    for k, msg in enumerate(encoders[1:]):
        assert msg.counts == plant.measure().encoder_counts, k
        plant.step(0.0)


def test_the_config_files_wait_for_the_graph_the_launcher_starts_without_a_recorder():
    from vdc_experiments import config

    plant = config.load_node_parameters(config.CONFIG_DIR / 'plant.yaml', 'hydraulic_plant_sim')
    bridge = config.load_node_parameters(config.CONFIG_DIR / 'bridge.yaml', 'hardware_bridge')
    assert plant['sim.required_subscribers'] == graph.required_subscribers(False)
    assert bridge['required_subscribers'] == graph.required_subscribers(False)
    trajectory = config.load_node_parameters(config.CONFIG_DIR / 'trajectory.yaml',
                                             'trajectory_gen')
    reference = [e for e in graph.required_subscribers(False) if e.startswith('reference=')]
    assert trajectory['required_subscribers'] == reference


def test_the_trajectory_follows_the_clock_only_once_its_reference_has_its_subscribers(
        tmp_path):
    # The plant starts tick 0 once it sees the trajectory's /clock subscription. That
    # subscription must wait for the trajectory's own publisher to match every reference
    # subscriber the plant waits for: the plant's count of the graph can run ahead of the
    # trajectory's matching (a recorder started beside another graph once missed
    # references 0..201). Here two are required and one listener is up: no /clock
    # subscription but the sim-time clock's own; a second listener opens the gate.
    g = graph.Graph()
    g.start('trajectory', graph.node_command('trajectory', {
        'mode': 'lockstep', 'duration': 1.0,
        'required_subscribers': ['reference=2', 'encoder=5']}, use_sim_time=True),
        tmp_path / 'logs')
    first = Listener('ref_a')
    second = None
    try:
        first.listen(Reference, topics.REFERENCE)
        first.start()
        node = first.node
        deadline = time.monotonic() + 20.0
        while time.monotonic() < deadline and node.count_subscribers('/clock') < 1:
            time.sleep(0.05)
        assert node.count_subscribers('/clock') == 1  # use_sim_time's TimeSource only
        time.sleep(2.0)
        assert node.count_subscribers('/clock') == 1, 'followed /clock with one of two'
        second = Listener('ref_b')
        second.listen(Reference, topics.REFERENCE)
        second.start()
        deadline = time.monotonic() + 10.0
        while time.monotonic() < deadline and node.count_subscribers('/clock') < 2:
            time.sleep(0.05)
        assert node.count_subscribers('/clock') == 2, 'the gate did not open'
    finally:
        codes = g.stop()  # first: a failed assertion must not leave the process running
        for listener in (first, second):
            if listener is not None:
                listener.close()
    assert codes == {'trajectory': 0}, g.tail('trajectory')


def report(bag: Path) -> dict:
    return yaml.safe_load((bag / 'recording_report.yaml').read_text())


def test_a_graph_started_with_the_recorder_records_from_tick_0_with_nothing_missing(tmp_path):
    duration = 1.0
    ticks = int(duration * 1e3)
    bag = tmp_path / 'bag'
    g = graph.start_lockstep('vdc_bsi', duration, tmp_path / 'logs', bag)
    finish(g)
    rep = report(bag)
    for topic in ('/encoder', '/pressures', '/reference', '/valve_command',
                  '/controller_status', '/clock'):
        counts = rep['topics'][topic]
        assert counts['expected'] == ticks and counts['missing'] == 0, (topic, counts)
        assert counts['run_start'] == 0 and counts['missing_at_start'] == 0, (topic, counts)
    # The plant's announcement is in the bag too (latched, recorded transient local).
    assert bagio.topic_counts(bag).get('/run_start') == 1
    stamps = [bagio.stamp_ns(m) for _, m in bagio.topic_messages(bag, 'encoder')]
    assert stamps == [k * PERIOD_NS for k in range(ticks)]


def test_a_recorder_started_after_the_run_began_reports_the_missing_start(tmp_path):
    # Long enough that the run is still going when the recorder, started at tick 300, has
    # subscribed (at lock-step RTF 1.2, 4 s once ended before a recorder under CI load did).
    duration = 12.0
    ticks = int(duration * 1e3)
    bag = tmp_path / 'late'
    logs = tmp_path / 'logs'
    watch = Listener('watch')
    watch.listen(Encoder, 'encoder')
    watch.start()
    g = graph.start_lockstep('vdc_bsi', duration, logs, None)
    try:
        deadline = time.monotonic() + 60.0
        while not any(s >= 300 * PERIOD_NS for s in watch.stamps('encoder')):
            assert time.monotonic() < deadline, g.tail('plant')
            time.sleep(0.05)
        g.start('recorder', graph.node_command('recorder', {'output': str(bag)},
                                               use_sim_time=True), logs)
        finish(g)
    finally:
        g.stop()
        watch.close()
    rep = report(bag)
    enc = rep['topics']['/encoder']
    first = min(bagio.stamp_ns(m) for _, m in bagio.topic_messages(bag, 'encoder'))
    assert first >= 300 * PERIOD_NS
    # Expected from tick 0 (not from the first message received): what was missed shows.
    assert enc['expected'] == ticks, enc
    assert enc['missing'] == ticks - enc['received'] + enc['repeated'] > 0, enc
    assert enc['run_start'] == 0 and enc['missing_at_start'] == first // PERIOD_NS, enc
    recorder_log = g.logs['recorder'].read_text(errors='replace')
    assert 'after the run started' in recorder_log, recorder_log
