"""The node graph as real processes over real DDS (Fast DDS), recorded by the recorder node.

Needs the built workspace and the ROS environment (``make test`` provides both).
"""

import os
import subprocess
import time
from pathlib import Path

import numpy as np
import pytest
import yaml

if not os.environ.get('CI'):
    # Outside CI, a checkout without ROS skips these; in CI a missing ROS is a failure.
    pytest.importorskip('rclpy', reason='needs ROS 2: run through make test')

from hydraulic_plant_sim import HydraulicPlant  # noqa: E402
from vdc_bags import bagio  # noqa: E402
from vdc_bringup import graph  # noqa: E402
from vdc_common.realtime import (  # noqa: E402
    CPU_LATENCY_DEVICE,
    EXECUTORS,
    RealtimeConfig,
    cpu_latency_limit,
)
from vdc_controller import registry  # noqa: E402
from vdc_experiments import closed_loop, config  # noqa: E402

pytestmark = pytest.mark.ros
DURATION = 2.0
TICKS = int(DURATION / 1e-3)
TOPICS = ('/clock', '/encoder', '/pressures', '/reference', '/valve_command',
          '/controller_status')


def run_graph(tmp: Path, law: str, name: str, **kwargs: object) -> Path:
    bag = tmp / name
    g = graph.start_lockstep(law, DURATION, tmp / f'logs_{name}', bag, **kwargs)
    try:
        assert g.wait('plant', timeout=graph.RUN_TIMEOUT) == 0, g.tail('plant')
    finally:
        codes = g.stop()
    assert all(code == 0 for code in codes.values()), (codes, {
        name: g.tail(name, 40) for name, code in codes.items() if code != 0})
    return bag


@pytest.fixture(scope='module')
def bags(tmp_path_factory):
    tmp = tmp_path_factory.mktemp('graph')
    # The second run spins every node in the other executor (realtime.executor): the two
    # record the same bytes (test_two_lock_step_runs_record_identical_messages).
    other = next(e for e in EXECUTORS if e != RealtimeConfig().executor)
    return {
        'first': run_graph(tmp, 'vdc_adaptive', 'first'),
        'second': run_graph(tmp, 'vdc_adaptive', 'second',
                            node_params={'realtime.executor': other}),
        'pid': run_graph(tmp, 'pid', 'pid'),
        # plant, trajectory and controller in one process (vdc_bringup.composed)
        'composed': run_graph(tmp, 'vdc_adaptive', 'composed', composed=True),
    }


def test_bag_is_rosbag2_mcap_and_every_topic_flows(bags):
    bag = bags['first']
    assert (bag / 'metadata.yaml').exists()
    assert list(bag.glob('*.mcap'))
    counts = bagio.topic_counts(bag)
    for topic in TOPICS:
        assert counts.get(topic, 0) > 0, (topic, counts)


def test_exactly_one_message_per_tick_on_every_topic(bags):
    for bag in bags.values():
        for topic in ('encoder', 'pressures', 'reference', 'valve_command',
                      'controller_status'):
            stamps = [m.header.stamp.sec * 10**9 + m.header.stamp.nanosec
                      for _, m in bagio.topic_messages(bag, topic)]
            assert stamps == [k * 1_000_000 for k in range(TICKS)], topic
        clock = [m.clock.sec * 10**9 + m.clock.nanosec
                 for _, m in bagio.topic_messages(bag, '/clock')]
        assert clock == [k * 1_000_000 for k in range(TICKS)]


@pytest.mark.parametrize('other', ['second', 'composed'])
def test_two_lock_step_runs_record_identical_messages(bags, other):
    """The other executor, or the loop composed in one process: the same bytes."""
    # Every data topic; /diagnostics is the nodes' once-a-second health report on the wall
    # clock, so its count depends on how long a run took.
    first = bagio.raw_messages(bags['first'])
    second = bagio.raw_messages(bags[other])
    assert len(first.pop('/diagnostics')) > 0
    second.pop('/diagnostics')
    assert first.keys() == second.keys()
    for topic in first:
        assert len(first[topic]) == len(second[topic]), topic
        assert first[topic] == second[topic], topic


def test_the_composed_loop_by_direct_calls_answers_as_separate_processes(bags, tmp_path):
    """Only /controller_status recorded: the loop's other topics are intra-process calls.

    With nothing outside the composed process subscribed to them, encoder, pressures,
    reference and valve_command never reach DDS (``vdc_ros_common.intra_process``);
    the status, which carries every input and the law's output of each tick, must still be
    the separate processes' to the byte.
    """
    required = [entry for entry in graph.required_subscribers(False)
                if not entry.startswith(('controller_status=', '/clock='))]
    # the recorder's status subscription; /clock: the trajectory's two, the controller's,
    # and the recorder's time source
    required += ['controller_status=1', '/clock=4']
    bag = run_graph(tmp_path, 'vdc_adaptive', 'direct', composed=True,
                    recorder_params={'include': '^/controller_status$'},
                    # the plant's list, and the trajectory's (the composed process's
                    # nodes each read their own)
                    plant_params={'sim.required_subscribers': required,
                                  'required_subscribers': required})
    direct = bagio.raw_messages(bag)
    assert set(direct) == {'/controller_status'}
    first = bagio.raw_messages(bags['first'])['/controller_status']
    assert len(direct['/controller_status']) == TICKS
    assert direct['/controller_status'] == first
    log = (tmp_path / 'logs_direct' / 'plant.log').read_text()
    # /clock: the recorder's time source follows it
    assert (f'by direct call (messages) /encoder ({TICKS}), /pressures ({TICKS}), '
            f'/reference ({TICKS}), /valve_command ({TICKS}); '
            'on DDS, subscribed elsewhere: /clock') in log


@pytest.mark.parametrize('law, name', [('vdc_adaptive', 'first'), ('pid', 'pid')])
def test_lock_step_run_matches_the_offline_run(bags, law, name):
    log = bagio.read_run(bags[name])
    period = config.common_parameters()['control_period']
    controller = registry.make_law(law, config.controller_parameters(), period)
    profile = config.reference_profile()
    plant = HydraulicPlant(config.plant_params(), theta0=profile(0.0)[0], period=period)
    offline = closed_loop.run(controller, plant, profile, DURATION)
    for key in ('theta_d', 'theta', 'error', 'u', 'u_d', 'p_a', 'p_b'):
        assert np.max(np.abs(log[key] - offline[key])) <= 1e-9, key
    if law != 'pid':
        for key in ('theta_b1', 'theta_b3'):
            assert np.max(np.abs(log[key] - offline[key])) <= 1e-9, key


@pytest.mark.parametrize('node, override, words', [
    ('controller', 'vdc.lam:=-1.0', 'vdc.lam'),
    ('controller', 'vdc.lam:=fast', 'vdc.lam'),
    ('controller', 'bsi.gamma:=[0.02, 2.5, 0.02]', 'bsi.gamma'),
    ('controller', 'law:=lqr', 'law'),
    ('plant', 'bulk_modulus:=-1.0', 'bulk_modulus'),
    ('trajectory', 'sine.frequency:=0.0', 'frequency'),
])
def test_bad_parameter_stops_the_node_with_a_clear_message(tmp_path, node, override, words):
    cmd = graph.node_command(node) + ['-p', override]
    start = time.monotonic()
    result = subprocess.run(cmd, capture_output=True, text=True, timeout=30)
    assert result.returncode != 0
    assert time.monotonic() - start < 30
    output = result.stdout + result.stderr
    assert words in output, output
    assert 'Traceback' not in output, output
    # The line names the node, as its own log lines do, not its class (issue 13, 12).
    assert f'[FATAL] [{NODE_NAMES[node]}]: invalid parameter' in output, output


NODE_NAMES = {'controller': 'vdc_controller', 'plant': 'hydraulic_plant_sim',
              'trajectory': 'trajectory_gen'}


@pytest.mark.parametrize('override, words, name', [
    ('law:=lqr', 'law', 'vdc_controller'),
    ('sim.duration:=-1.0', 'sim.duration', 'hydraulic_plant_sim'),
    ('mode:=realtime', 'mode must be lockstep', 'hydraulic_plant_sim'),
])
def test_the_composed_loop_refuses_a_bad_parameter_with_one_line(override, words, name):
    """Each node of the composed process validates its own; real time is refused."""
    cmd = graph.node_command('composed') + ['-p', override]
    result = subprocess.run(cmd, capture_output=True, text=True, timeout=60)
    output = result.stdout + result.stderr
    assert result.returncode == 2, output
    assert f'[FATAL] [{name}]: invalid parameter' in output and words in output, output
    assert 'Traceback' not in output, output


def test_a_fatal_line_names_the_remapped_node():
    cmd = graph.node_command('controller', {'law': 'lqr'}) + [
        '-r', '__ns:=/arm1', '-r', 'vdc_controller:__node:=ctl']
    result = subprocess.run(cmd, capture_output=True, text=True, timeout=30)
    assert result.returncode == 2
    assert '[FATAL] [arm1.ctl]: invalid parameter: law' in result.stderr, result.stderr


def test_lock_step_without_recorder_starts_and_completes(tmp_path):
    # record false: the plant waits for graph.required_subscribers(False), no recorder.
    g = graph.start_lockstep('vdc_bsi', DURATION, tmp_path / 'logs', bag=None)
    try:
        assert 'recorder' not in g.processes
        assert g.wait('plant', timeout=graph.RUN_TIMEOUT) == 0, g.tail('plant')
    finally:
        codes = g.stop()
    assert all(code == 0 for code in codes.values()), (codes, {
        name: g.tail(name, 40) for name, code in codes.items() if code != 0})
    log = g.logs['plant'].read_text(errors='replace')
    assert f'run complete: {TICKS} ticks' in log and ', 0 commands rejected' in log, log


def test_every_node_gets_common_yaml_after_its_own_file():
    # After the node's own file, so that a -p override beats the file (graph docstring;
    # test_bad_parameter_stops_the_node_with_a_clear_message overrides file values).
    common = str(config.CONFIG_DIR / 'common.yaml')
    for node in ('plant', 'trajectory', 'controller', 'bridge', 'recorder'):
        cmd = graph.node_command(node, {'mode': 'realtime'})
        files = [cmd[i + 1] for i, arg in enumerate(cmd) if arg == '--params-file']
        own = graph.NODES[node][2]
        assert files == ([str(config.CONFIG_DIR / own)] if own else []) + [common], node
        assert cmd[-2:] == ['-p', 'mode:=realtime']


def test_an_empty_string_override_reaches_the_node_as_an_empty_string():
    """``-p name:=`` with nothing after it fails rcl's init; the command quotes it instead.

    (``bench_realtime`` runs the loop on any CPU with ``realtime.cpu_affinity: ''`` over
    config/realtime.yaml's.)
    """
    import rclpy
    from rclpy.context import Context

    cmd = graph.node_command('plant', {'realtime.cpu_affinity': '', 'sim.duration': 2.0})
    context = Context()
    rclpy.init(args=cmd, context=context)
    try:
        node = rclpy.create_node(graph.NODES['plant'][0], context=context,
                                 automatically_declare_parameters_from_overrides=True)
        assert node.get_parameter('realtime.cpu_affinity').value == ''
        assert node.get_parameter('sim.duration').value == 2.0
        node.destroy_node()
    finally:
        rclpy.try_shutdown(context=context)


def last_status(bag: Path, topic: str):
    return list(bagio.topic_messages(bag, topic))[-1][1]


def test_two_lock_step_graphs_at_once_in_two_namespaces(tmp_path):
    """Issue 13, defect 7: two graphs at once, each with its own /clock, both clean.

    Every node of a namespaced graph remaps /clock into the namespace
    (``graph.namespace_arguments``); with the global /clock the controllers read each
    other's ticks (hundreds of stale events, rejected commands).
    """
    graphs = {ns: graph.start_lockstep('vdc_bsi', DURATION, tmp_path / f'logs{ns}',
                                       tmp_path / ns.strip('/'), namespace=ns)
              for ns in ('/arm1', '/arm2')}
    try:
        for g in graphs.values():
            assert g.supervise('plant', timeout=graph.RUN_TIMEOUT) == 0, g.tail('plant')
    finally:
        codes = {ns: g.stop() for ns, g in graphs.items()}
    for ns, g in graphs.items():
        assert all(c == 0 for c in codes[ns].values()), (ns, codes[ns])
        bag = tmp_path / ns.strip('/')
        counts = bagio.topic_counts(bag)
        other = '/arm2' if ns == '/arm1' else '/arm1'
        # The recorder of a namespaced graph records its own namespace (and /diagnostics).
        assert not [t for t in counts if t.startswith(other) or t == '/clock'], counts
        for topic in ('encoder', 'pressures', 'reference', 'valve_command',
                      'controller_status'):
            assert counts[f'{ns}/{topic}'] == TICKS, (ns, topic, counts)
            stamps = [m.header.stamp.sec * 10**9 + m.header.stamp.nanosec
                      for _, m in bagio.topic_messages(bag, topic)]
            assert stamps == [k * 1_000_000 for k in range(TICKS)], (ns, topic)
        clock = [m.clock.sec * 10**9 + m.clock.nanosec
                 for _, m in bagio.topic_messages(bag, 'clock')]
        assert clock == [k * 1_000_000 for k in range(TICKS)], ns
        status = last_status(bag, 'controller_status')
        assert status.stale_events == 0 and status.rejected_inputs == 0, ns
        log = g.logs['plant'].read_text(errors='replace')
        assert f'run complete: {TICKS} ticks' in log and ', 0 commands rejected' in log, log


def test_the_graph_ends_with_the_run(tmp_path):
    """Issue 13, defect 5: the plant's exit ends the graph; every node then stops cleanly."""
    g = graph.start_lockstep('vdc', 0.5, tmp_path / 'logs', tmp_path / 'bag')
    try:
        assert g.supervise('plant', timeout=graph.RUN_TIMEOUT) == 0, g.tail('plant')
    finally:
        codes = g.stop()
    assert codes == dict.fromkeys(('recorder', 'controller', 'trajectory', 'plant'), 0), codes
    assert (tmp_path / 'bag' / 'metadata.yaml').exists()


def test_a_node_that_fails_at_start_ends_the_graph_with_its_error(tmp_path):
    """Issue 13, defect 5: law:=foo exits 2; the graph stops at once, naming it."""
    g = graph.start_lockstep('no_such_law', 60.0, tmp_path / 'logs', tmp_path / 'bag')
    started = time.monotonic()
    try:
        with pytest.raises(graph.GraphError, match='controller exited with code 2') as err:
            g.supervise('plant', timeout=graph.RUN_TIMEOUT)
        # at once, not with the run: the plant is still there, waiting for its controller
        assert g.processes['plant'].poll() is None, g.tail('plant')
        assert 'run complete' not in g.logs['plant'].read_text(errors='replace')
        print(f'controller exit -> graph error {time.monotonic() - started:.1f} s after start')
        assert 'no_such_law' in str(err.value)  # the node's own message comes with it
    finally:
        codes = g.stop()
    assert codes['controller'] == 2
    # The others stopped on the SIGINT with exit 0, none had to be killed, wherever in
    # their start the SIGINT came (vdc_ros_common.entry: even in rclpy's C-extension init).
    assert all(proc.poll() is not None for proc in g.processes.values())
    assert all(c == 0 for name, c in codes.items() if name != 'controller'), codes


def test_real_time_mode_reports_loop_timing(tmp_path):
    bag = tmp_path / 'rt'
    g = graph.start_realtime('vdc', 6.0, tmp_path / 'logs_rt', bag)
    try:
        assert g.wait('plant', timeout=graph.RUN_TIMEOUT) == 0, g.tail('plant')
    finally:
        g.stop()
    log = bagio.read_run(bag)
    assert len(log['t']) > 0  # the controller answered samples (how many: below)
    period = log['period'][np.isfinite(log['period'])]
    assert np.all(period > 0.0)
    assert 0.5e-3 < np.median(period) < 5e-3  # about the 1 ms plant timer
    assert np.all(log['latency'] >= 0.0) and np.median(log['latency']) < 5e-3
    # Stamps are wall-clock times; the loop closes and keeps the arm inside its stroke.
    # (Tracking quality on the wall clock depends on the machine's load: bench_realtime.)
    assert log['t'][0] > 1e9
    assert np.all(np.abs(log['u']) <= 10.0)
    assert -5.0 < np.degrees(log['theta']).min() and np.degrees(log['theta']).max() < 35.0
    # sim.duration is wall time in real time: from the first sample (its
    # stamp is run_start, latched) to the last, the plant's wall clock spans 6 s, however
    # many ticks the machine's load allowed.
    report = yaml.safe_load((bag / 'recording_report.yaml').read_text())['topics']
    first = report['/encoder']['run_start']
    # The plant's start gate waited for the recorder: it has the first sample.
    for topic in ('/encoder', '/pressures', '/joint_states'):
        assert report[topic]['missing_at_start'] == 0, (topic, report[topic])
    stamps = np.array([bagio.stamp_ns(m) for _, m in bagio.topic_messages(bag, 'encoder')])
    # The law runs from the first sample the controller receives on: a sample's pressures
    # come before its encoder message (the plant publishes them first, the controller takes
    # them first), and an encoder message that comes before any pressures waits for its
    # own (test_controller_node.py). Which sample that is, the gate does not decide: it
    # sees the plant's writers matched with the controller's readers, while the readers can
    # match the writers later (Fast DDS's endpoint discovery, repaired on its builtin
    # writers' heartbeat): in two clean CI runs the law ran from the first sample, in one
    # from the second, in one from 680 ms in, with no sample at the controller before.
    statuses = [bagio.stamp_ns(m) for _, m in bagio.topic_messages(bag, 'controller_status')]
    assert min(set(statuses) & {int(s) for s in stamps}) == min(statuses)
    # At least 99 % of the ticks answered, or the plant said on /diagnostics that they were
    # not (its loop health): how many a loaded or slow host allows is bench_realtime's.
    answered = len(set(statuses) & {int(s) for s in stamps}) / len(stamps)
    if answered < 0.99:
        reports = [status.message for _, array in bagio.topic_messages(bag, 'diagnostics')
                   for status in array.status if status.name.endswith('hydraulic_plant_sim')]
        assert any('loop behind' in text for text in reports), (answered, set(reports))
    span = (stamps[-1] - first) * 1e-9
    longest_gap = np.max(np.diff(stamps)) * 1e-9  # the last tick may come this late
    assert 6.0 - 0.02 <= span <= 6.0 + longest_gap, (span, longest_gap, len(stamps))
    assert 'run complete' in g.logs['plant'].read_text()


@pytest.mark.skipif(os.geteuid() != 0, reason='SCHED_FIFO needs root or CAP_SYS_NICE')
def test_realtime_parameters_apply_to_every_thread_of_a_loop_node(tmp_path):
    """realtime.*: SCHED_FIFO, affinity, mlockall and gc.freeze, on the DDS threads too."""
    g = graph.Graph()
    g.start('controller', graph.node_command('controller', {
        'mode': 'realtime', 'realtime.priority': 10, 'realtime.cpu_affinity': 0,
        'realtime.lock_memory': True, 'realtime.gc_freeze': True}), tmp_path)
    try:
        g.wait_for_log('controller', 'real time:')
        pid = g.processes['controller'].pid
        tids = [int(t) for t in os.listdir(f'/proc/{pid}/task')]
        policies = {tid: os.sched_getscheduler(tid) for tid in tids}
        status = Path(f'/proc/{pid}/status').read_text()
        affinity = os.sched_getaffinity(pid)
    finally:
        g.stop()
    log = g.logs['controller'].read_text()
    assert 'real time: CPU affinity [0], SCHED_FIFO priority 10, memory locked' in log, log
    assert len(tids) > 3  # the executor and Fast DDS's threads
    assert set(policies.values()) == {os.SCHED_FIFO}, policies
    assert affinity == {0}
    assert int(next(line.split()[1] for line in status.splitlines()
                    if line.startswith('VmLck'))) > 0


@pytest.mark.skipif(os.geteuid() != 0, reason='a negative nice needs root or CAP_SYS_NICE')
def test_realtime_nice_applies_to_every_thread_of_a_node(tmp_path):
    """realtime.nice: the normal scheduler at a lower nice, the DDS threads included."""
    g = graph.Graph()
    g.start('trajectory', graph.node_command('trajectory', {
        'mode': 'realtime', 'realtime.nice': -3}), tmp_path)
    try:
        g.wait_for_log('trajectory', 'real time:')
        pid = g.processes['trajectory'].pid
        tids = [int(t) for t in os.listdir(f'/proc/{pid}/task')]
        nices = {tid: os.getpriority(os.PRIO_PROCESS, tid) for tid in tids}
        policies = {tid: os.sched_getscheduler(tid) for tid in tids}
    finally:
        g.stop()
    assert 'real time: nice -3' in g.logs['trajectory'].read_text()
    assert len(tids) > 3  # the executor and Fast DDS's threads
    assert set(nices.values()) == {-3}, nices
    assert set(policies.values()) == {os.SCHED_OTHER}


@pytest.mark.skipif(not os.access(CPU_LATENCY_DEVICE, os.W_OK), reason='needs root')
def test_realtime_cpu_latency_holds_while_the_node_runs(tmp_path):
    """realtime.cpu_latency: the system's PM QoS limit while the node runs, and after it."""
    before = cpu_latency_limit()
    g = graph.Graph()
    g.start('plant', graph.node_command('plant', {
        'mode': 'realtime', 'realtime.cpu_latency': 3, 'realtime.spin_margin': 0.0003}),
        tmp_path)
    try:
        g.wait_for_log('plant', 'real time:')
        during = cpu_latency_limit()
    finally:
        g.stop()
    assert 'real time: CPU latency limit 3 us' in g.logs['plant'].read_text()
    assert during == min(3, before)
    assert cpu_latency_limit() == before


@pytest.mark.parametrize('setting, words', [
    ({'realtime.spin_margin': 0.002}, 'realtime.spin_margin'),
    ({'realtime.spin_margin': 0.0003, 'realtime.executor': 'single'},
     "realtime.spin_margin = 0.0003 s with realtime.executor = 'single'"),
    ({'realtime.cpu_latency': -5}, 'realtime.cpu_latency'),
])
def test_a_bad_wakeup_setting_stops_the_node_naming_it(setting, words):
    result = subprocess.run(graph.node_command('plant', setting), capture_output=True,
                            text=True, timeout=30)
    assert result.returncode == 2
    assert words in result.stderr, result.stderr


def test_a_bad_realtime_setting_stops_the_node_naming_it():
    cmd = graph.node_command('plant', {'realtime.priority': 100})
    result = subprocess.run(cmd, capture_output=True, text=True, timeout=30)
    assert result.returncode == 2
    assert 'realtime.priority = 100' in result.stderr, result.stderr


def test_nodes_run_on_udp_only_with_the_profile_s_socket_buffers(tmp_path):
    """config/fastdds_localhost.xml reaches the nodes: no shared memory, 4 MiB sockets.

    Under ``ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST`` (the tests' setting before) rmw_fastrtps
    added its shared-memory transport, and a publisher to a SIGKILLed subscriber blocked for
    seconds (docs/realtime.md). Fast DDS 2.14 names its threads by transport (``dds.shm.*``
    for shared memory, ``dds.udp.<port>`` for a UDP receiver).
    """
    g = graph.Graph()
    g.start('trajectory', graph.node_command('trajectory', {'mode': 'realtime'}), tmp_path)
    try:
        g.wait_for_log('trajectory', 'reference')
        pid = g.processes['trajectory'].pid
        names = {(Path(f'/proc/{pid}/task') / t / 'comm').read_text().strip()
                 for t in os.listdir(f'/proc/{pid}/task')}
        sockets = subprocess.run(['ss', '-uampn'], capture_output=True, text=True,
                                 timeout=10).stdout.splitlines()
    finally:
        g.stop()
    assert any(n.startswith('dds.udp.') for n in names), names
    assert not any(n.startswith('dds.shm') for n in names), names
    receive = [int(sockets[i + 1].split(',rb')[1].split(',')[0])
               for i, line in enumerate(sockets[:-1]) if f'pid={pid},' in line]
    assert receive and max(receive) >= 4 << 20, receive  # the kernel doubles what is asked
    addresses = {line.split()[3].rsplit(':', 1)[0] for line in sockets if f'pid={pid},' in line}
    assert addresses <= {'127.0.0.1', '0.0.0.0', '239.255.0.1'}, addresses  # loopback only
