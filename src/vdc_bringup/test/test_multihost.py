"""Two hosts emulated by two network namespaces joined by a veth pair (issue 13).

The rig host (namespace ``rig``) runs the plant, or the hardware bridge with the target
emulator; the control host (namespace ``control``) runs the controller, the trajectory and
the recorder. Each namespace has its own loopback and one veth end, so the only way
between them is the veth link, as between two computers on one Ethernet segment. DDS does
the distribution: the nodes get the environment of ``docs/multihost.md`` (the session's
``ROS_DOMAIN_ID``, ``ROS_AUTOMATIC_DISCOVERY_RANGE=SUBNET``, and config/dds.env: UDPv4 only,
no shared memory, which would bypass the link between namespaces of one kernel)
and nothing else changes. The tests check that the nodes really ran in their namespaces,
that the data crossed the veth, and that lock-step and real-time runs are recorded
completely; and that two hosts on subnets joined by a router, which does not pass the
discovery multicast, find each other through ``ROS_STATIC_PEERS`` and only through it.

Needs root (``ip netns add``); without it, or where the kernel refuses network namespaces,
the tests skip and say why. Needs the built workspace and the ROS environment.
"""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import time
from collections.abc import Iterator
from dataclasses import dataclass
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
from vdc_common.modes import Mode  # noqa: E402
from vdc_controller import registry  # noqa: E402
from vdc_experiments import closed_loop, config  # noqa: E402

pytestmark = pytest.mark.ros
PERIOD_NS = 1_000_000
DATA_TOPICS = ('/encoder', '/pressures', '/reference', '/valve_command', '/controller_status')
#: One Ethernet segment: (rig, control) addresses on one /24.
SEGMENT = ('10.213.0.1', '10.213.0.2')
#: Two segments joined by a router: rig 10.213.1.2 (router .1), control 10.213.2.2 (.1).
ROUTED = ('10.213.1.2', '10.213.2.2')


@dataclass
class Hosts:
    """Two network namespaces, ``rig`` and ``control``, as two computers.

    ``multicast``: one segment, a veth pair between them (each end named as its namespace),
    discovery by multicast (``ROS_AUTOMATIC_DISCOVERY_RANGE=SUBNET``). Otherwise two
    segments joined by a third namespace that routes unicast and, like any router without
    multicast routing, not the discovery multicast: the hosts find each other only by
    unicast (``LOCALHOST`` plus ``ROS_STATIC_PEERS``), as where a network drops multicast.
    The names carry the test process's pid, so parallel sessions do not collide.
    """

    rig: str
    control: str
    multicast: bool = True

    @classmethod
    def for_this_process(cls, multicast: bool) -> Hosts:
        tag = f'{os.getpid()}{"" if multicast else "u"}'
        return cls(rig=f'vdcr{tag}', control=f'vdcc{tag}', multicast=multicast)

    @property
    def router(self) -> str | None:
        return None if self.multicast else f'{self.rig}x'

    @property
    def namespaces(self) -> list[str]:
        return [self.rig, self.control] + ([self.router] if self.router else [])

    def address(self, ns: str) -> str:
        addresses = SEGMENT if self.multicast else ROUTED
        return addresses[0] if ns == self.rig else addresses[1]

    def peer(self, ns: str) -> str:
        """The other host's address."""
        return self.address(self.control if ns == self.rig else self.rig)

    def ip(self, *args: str) -> None:
        subprocess.run(['ip', *args], check=True, capture_output=True, text=True, timeout=10)

    def create(self) -> None:
        """Namespaces, veth pairs, addresses, routes."""
        for ns in self.namespaces:
            self.ip('netns', 'add', ns)
            self.ip('-n', ns, 'link', 'set', 'lo', 'up')
        router = self.router
        if router is None:
            self.ip('link', 'add', self.rig, 'netns', self.rig, 'type', 'veth',
                    'peer', 'name', self.control, 'netns', self.control)
        else:
            subprocess.run(['ip', 'netns', 'exec', router, 'sh', '-c',
                            'echo 1 > /proc/sys/net/ipv4/ip_forward'], check=True, timeout=10)
            for ns in (self.rig, self.control):
                gateway = self.address(ns).rsplit('.', 1)[0] + '.1'
                self.ip('link', 'add', ns, 'netns', ns, 'type', 'veth',
                        'peer', 'name', f'{ns}g', 'netns', router)
                self.ip('-n', router, 'addr', 'add', f'{gateway}/24', 'dev', f'{ns}g')
                self.ip('-n', router, 'link', 'set', f'{ns}g', 'up')
        for ns in (self.rig, self.control):
            self.ip('-n', ns, 'addr', 'add', f'{self.address(ns)}/24', 'dev', ns)
            self.ip('-n', ns, 'link', 'set', ns, 'up')
            if router is None:
                # Discovery multicast (239.255.0.1): a route, as there is no default one.
                self.ip('-n', ns, 'route', 'add', '224.0.0.0/4', 'dev', ns)
            else:
                gateway = self.address(ns).rsplit('.', 1)[0] + '.1'
                self.ip('-n', ns, 'route', 'add', 'default', 'via', gateway)

    def delete(self) -> None:
        """Remove the namespaces (the veth pairs go with them); idempotent."""
        for ns in self.namespaces:
            subprocess.run(['ip', 'netns', 'delete', ns], capture_output=True, timeout=10)

    def exists(self) -> bool:
        listed = subprocess.run(['ip', 'netns', 'list'], capture_output=True, text=True,
                                timeout=10).stdout.split()
        return any(ns in listed for ns in self.namespaces)

    def environment(self, ns: str) -> dict[str, str]:
        """The DDS environment of a node on host ``ns`` (docs/multihost.md)."""
        env = {'ROS_DOMAIN_ID': os.environ['ROS_DOMAIN_ID'], **config.dds_environment()}
        if self.multicast:
            env['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'SUBNET'
        else:
            env.update(ROS_AUTOMATIC_DISCOVERY_RANGE='LOCALHOST', ROS_STATIC_PEERS=self.peer(ns))
        return env

    def command(self, ns: str, cmd: list[str], env: dict[str, str] | None = None) -> list[str]:
        """``cmd`` run in namespace ``ns`` with ``env`` (by default ``environment(ns)``).

        ``ip netns exec`` and ``env`` both exec, so the process started is the node itself
        (``Graph.stop``'s SIGINT reaches it).
        """
        env = self.environment(ns) if env is None else env
        return ['ip', 'netns', 'exec', ns, 'env', *(f'{k}={v}' for k, v in env.items()), *cmd]

    def namespace_inode(self, ns: str) -> int:
        return os.stat(f'/run/netns/{ns}').st_ino

    def tx_bytes(self, ns: str) -> int:
        """Bytes sent out of the namespace's veth end so far."""
        out = subprocess.run(['ip', '-n', ns, '-j', '-s', 'link', 'show', 'dev', ns],
                             check=True, capture_output=True, text=True, timeout=10).stdout
        return int(json.loads(out)[0]['stats64']['tx']['bytes'])


@pytest.fixture(scope='module')
def hosts() -> Iterator[Hosts]:
    """Two hosts discovering by multicast."""
    yield from make_hosts(multicast=True)


@pytest.fixture(scope='module')
def unicast_hosts() -> Iterator[Hosts]:
    """Two hosts discovering by unicast to each other (ROS_STATIC_PEERS)."""
    yield from make_hosts(multicast=False)


def make_hosts(multicast: bool) -> Iterator[Hosts]:
    """The two namespaces, probed: skip with the reason when they cannot be made."""
    if shutil.which('ip') is None:
        pytest.skip('multi-host test needs iproute2 (ip) to create network namespaces')
    if os.geteuid() != 0:
        pytest.skip('multi-host test needs root to create network namespaces (ip netns add)')
    pair = Hosts.for_this_process(multicast)
    pair.delete()  # a namespace left by an earlier process with this pid
    try:
        pair.create()
    except subprocess.CalledProcessError as exc:
        pair.delete()
        pytest.skip(f'this machine refuses network namespaces or veth pairs: '
                    f'{" ".join(exc.cmd)}: {exc.stderr.strip()}')
    try:
        yield pair
    finally:
        pair.delete()
        assert not pair.exists(), 'network namespaces left behind'


def recorded(bag: Path) -> int:
    """Rig-host samples the recorder has flushed to its MCAP so far (read, not decoded).

    Only what the rig host publishes, which ends with the run; the controller's stale-input
    holds and a real-time trajectory go on after it.
    """
    from mcap.records import Channel, Message

    topics: dict[int, str] = {}
    count = 0
    for file in sorted(bag.glob('*.mcap')):
        for record in bagio.mcap_records(file):
            if isinstance(record, Channel):
                topics[record.id] = record.topic
            elif isinstance(record, Message):
                count += topics.get(record.channel_id) in ('/encoder', '/pressures', '/clock')
    return count


def finish(g: graph.Graph, last: str, bag: Path, timeout: float = graph.RUN_TIMEOUT
           ) -> None:
    """Wait for ``last`` to complete and the recorder to drain, stop every node (all exit 0).

    A recorder starved of CPU lags the run (by over a second under load here); stopped
    then, it would lose what DDS still holds for it. It has drained when its flushed
    samples stop growing over more than a flush period (0.5 s).
    """
    try:
        assert g.wait(last, timeout=timeout) == 0, g.tail(last, 40)
        previous, deadline = -1, time.monotonic() + 30.0
        while time.monotonic() < deadline:
            count = recorded(bag)
            if count == previous:
                break
            previous = count
            time.sleep(1.5)
    finally:
        codes = g.stop()
    assert all(code == 0 for code in codes.values()), (codes, {
        name: g.tail(name, 40) for name, code in codes.items() if code != 0})


def assert_in_namespaces(hosts: Hosts, g: graph.Graph, placement: dict[str, str]) -> None:
    """Every node process (the node itself, not a wrapper) is in its namespace."""
    for name, ns in placement.items():
        proc = g.processes[name]
        args = [str(a) for a in proc.args]
        node = next(a for a in args[args.index('env') + 1:] if '=' not in a)
        deadline = time.monotonic() + 10.0
        while True:  # until the fork has exec'd ip, ip env, and env the node
            cmdline = Path(f'/proc/{proc.pid}/cmdline').read_bytes().decode().split('\0')
            if Path(cmdline[0]).name not in ('ip', 'env') and node in cmdline:
                break
            assert time.monotonic() < deadline, (name, cmdline)
            time.sleep(0.01)
        link = os.readlink(f'/proc/{proc.pid}/ns/net')
        assert link == f'net:[{hosts.namespace_inode(ns)}]', (name, ns, link)


def tick_rate(plant_log: Path) -> float:
    """Lock-step ticks per wall second from the plant's 10 % progress line to the end."""
    lines = plant_log.read_text(errors='replace').splitlines()
    first = next(x for x in lines if 'progress 10 %' in x)
    last = next(x for x in lines if 'run complete: ' in x)
    ticks = int(last.split('run complete: ')[1].split(' ')[0])
    wall = log_time(last) - log_time(first)
    return 0.9 * ticks / wall


def log_time(line: str) -> float:
    """The wall time [s] of an rclpy log line: ``[INFO] [1797292239.087790034] [node]: ...``."""
    return float(line.split('] [')[1].split(']')[0])


def report(bag: Path) -> dict:
    return yaml.safe_load((bag / 'recording_report.yaml').read_text())['topics']


def start_control_host(hosts: Hosts, g: graph.Graph, logs: Path, bag: Path, law: str,
                       mode: Mode, duration: float, trajectory: bool = True) -> None:
    """Recorder and controller (and the trajectory) on the control host."""
    lockstep = mode is Mode.LOCKSTEP
    g.start('recorder', hosts.command(hosts.control, graph.node_command(
        'recorder', {'output': str(bag)}, use_sim_time=lockstep)), logs)
    g.start('controller', hosts.command(hosts.control, graph.node_command(
        'controller', {'law': law, 'mode': mode}, use_sim_time=lockstep)), logs)
    if trajectory:
        start_trajectory(hosts, g, logs, mode, duration)


def start_trajectory(hosts: Hosts, g: graph.Graph, logs: Path, mode: Mode,
                     duration: float) -> None:
    lockstep = mode is Mode.LOCKSTEP
    params = {'mode': mode, **({'duration': float(duration)} if lockstep else {})}
    g.start('trajectory', hosts.command(hosts.control, graph.node_command(
        'trajectory', params, use_sim_time=lockstep)), logs)


CONTROL_NODES = ('recorder', 'controller', 'trajectory')


HOSTS = {'multicast': 'hosts', 'static peers': 'unicast_hosts'}


@pytest.mark.parametrize('rig, discovery', [
    ('plant', 'multicast'), ('bridge', 'multicast'), ('plant', 'static peers')])
def test_lock_step_across_two_hosts_records_every_tick_and_equals_offline(
        request, tmp_path, rig, discovery):
    hosts = request.getfixturevalue(HOSTS[discovery])
    duration, law = 2.0, 'vdc_bsi'
    ticks = int(duration * 1e3)
    bag, logs = tmp_path / 'bag', tmp_path / 'logs'
    g = graph.Graph()
    sent_before = {ns: hosts.tx_bytes(ns) for ns in (hosts.rig, hosts.control)}
    rig_nodes = ('plant',) if rig == 'plant' else ('bridge', 'emulator')
    start = time.monotonic()
    try:
        start_control_host(hosts, g, logs, bag, law, Mode.LOCKSTEP, duration)
        required = graph.required_subscribers(True)
        if rig == 'plant':
            g.start('plant', hosts.command(hosts.rig, graph.node_command('plant', {
                'mode': Mode.LOCKSTEP, 'sim.duration': duration,
                'sim.required_subscribers': required})), logs)
        else:
            g.start('bridge', hosts.command(hosts.rig, graph.node_command('bridge', {
                'mode': Mode.LOCKSTEP, 'required_subscribers': required})), logs)
            g.start('emulator', hosts.command(hosts.rig, graph.emulator_command(
                Mode.LOCKSTEP, duration)), logs)
        assert_in_namespaces(hosts, g, {**{n: hosts.control for n in CONTROL_NODES},
                                        **{n: hosts.rig for n in rig_nodes}})
    except BaseException:
        g.stop()
        raise
    finish(g, rig_nodes[-1], bag)
    wall = time.monotonic() - start
    sent = {ns: hosts.tx_bytes(ns) - sent_before[ns] for ns in sent_before}
    rate = '' if rig != 'plant' else f', {tick_rate(g.logs["plant"]):.0f} ticks/s once running'
    print(f'lock-step across two hosts ({rig}, {discovery}): {ticks} ticks in {wall:.1f} s wall '
          f'(start-up included){rate}; over the veth rig->control '
          f'{sent[hosts.rig] / 1e6:.2f} MB, control->rig {sent[hosts.control] / 1e6:.2f} MB')
    # The samples and the commands crossed the link, the only way between the namespaces.
    assert sent[hosts.rig] > ticks * 200 and sent[hosts.control] > ticks * 50, sent
    counts = report(bag)
    for topic in (*DATA_TOPICS, '/clock'):
        entry = counts[topic]
        assert entry['expected'] == ticks and entry['missing'] == 0, (topic, entry)
        assert entry['missing_at_start'] == 0, (topic, entry)
        messages = [m for _, m in bagio.topic_messages(bag, topic.strip('/'))]
        stamps = [m.clock.sec * 10**9 + m.clock.nanosec if topic == '/clock'
                  else bagio.stamp_ns(m) for m in messages]
        assert stamps == [k * PERIOD_NS for k in range(ticks)], topic
    if rig == 'plant':  # the split changes no result: the offline loop to 1e-9
        log = bagio.read_run(bag)
        period = config.common_parameters()['control_period']
        controller = registry.make_law(law, config.controller_parameters(), period)
        profile = config.reference_profile()
        plant = HydraulicPlant(config.plant_params(), theta0=profile(0.0)[0], period=period)
        offline = closed_loop.run(controller, plant, profile, duration)
        for key in ('theta_d', 'theta', 'error', 'u', 'p_a', 'p_b'):
            assert np.max(np.abs(log[key] - offline[key])) <= 1e-9, key


def test_real_time_across_two_hosts_records_everything_published(hosts, tmp_path):
    # The rig I/O host: the bridge with the target emulator behind it (UDP on the rig's own
    # loopback). Its publishers are up before the target streams, so the bag can hold every
    # sample from the first one on. (The real-time plant publishes from its first timer
    # tick on: a reader not yet matched misses those, and the recorder reports them as
    # missing_at_start.)
    duration, law = 6.0, 'vdc_bsi'
    bag, logs = tmp_path / 'bag', tmp_path / 'logs'
    g = graph.Graph()
    try:
        start_control_host(hosts, g, logs, bag, law, Mode.REALTIME, duration)
        g.start('bridge', hosts.command(hosts.rig, graph.node_command(
            'bridge', {'mode': Mode.REALTIME})), logs)
        # the nodes up and the recorder subscribed across the link, then the samples flow
        graph.wait_until_started(g, graph.realtime_started(controller=True, recorder=True))
        time.sleep(2.0)  # the bridge's writers match those subscriptions (no log shows it)
        g.start('emulator', hosts.command(hosts.rig, graph.emulator_command(
            Mode.REALTIME, duration)), logs)
        assert_in_namespaces(hosts, g, {**{n: hosts.control for n in CONTROL_NODES},
                                        'bridge': hosts.rig, 'emulator': hosts.rig})
    except BaseException:
        g.stop()
        raise
    finish(g, 'emulator', bag)
    # Everything the rig host published reached the control host's recorder, in order:
    # the bridge's last status (after the target stopped) counts what it published.
    statuses = sorted((m for _, m in bagio.topic_messages(bag, 'bridge_status')),
                      key=lambda m: m.samples_accepted)
    published = statuses[-1].samples_accepted
    encoders = bagio.topic_messages(bag, 'encoder')
    stamps = [bagio.stamp_ns(m) for _, m in encoders]
    # (How many it published depends on the load: it drops samples that come over 5 ms
    # late, its safety limit, and a starved bridge sees most of them late.)
    assert published > 100, published
    assert len(stamps) == published, (len(stamps), published)
    assert stamps == sorted(stamps) and len(set(stamps)) == len(stamps)
    assert len(bagio.topic_messages(bag, 'pressures')) == published
    counts = report(bag)
    run_start = counts['/encoder']['run_start']
    assert stamps[0] == run_start, 'the first sample is missing'
    for topic in ('/encoder', '/pressures'):
        assert counts[topic]['missing_at_start'] == 0, (topic, counts[topic])
        assert counts[topic]['received'] == counts[topic]['written'] == published, topic
    # Everything the controller published is in the bag: every period it ran has its
    # status (ticks without a hole, from 0), and each status of the run its command (after
    # the run, the controller's stale-input holds race the recorder's shutdown).
    status = [m for _, m in bagio.topic_messages(bag, 'controller_status')]
    ticks = sorted({m.tick for m in status})
    assert ticks == list(range(len(ticks))), 'a controller_status is missing'
    ran = [m.tick for m in status if not m.law_held]
    assert len(ran) == len(set(ran)), 'a period recorded twice'
    commands = [m for _, m in bagio.topic_messages(bag, 'valve_command')]
    for_run = [sorted(s for s in map(bagio.stamp_ns, msgs) if s <= stamps[-1])
               for msgs in (status, commands)]
    assert for_run[0] == for_run[1], 'a status without its command, or the reverse'
    # The loop closed over the link: every period and latency is a real one (positive, and
    # stamped on the wall clock), every command within the valve's range, the arm in its
    # stroke. How fast, and how closely it tracks, is printed, not bounded: on the wall
    # clock it depends on the machine's load (tracking 1.1-1.3 deg here on a quiet machine,
    # 10 deg with the controller at 350 Hz; controller latency p50 8.9 ms on a 3.8x slower
    # host); bench_realtime measures them.
    log = bagio.read_run(bag)
    assert len(log['t']) > 100 and log['t'][0] > 1e9
    period = log['period'][np.isfinite(log['period'])]
    assert np.all(period > 0.0)
    assert np.all(log['latency'] >= 0.0)
    assert np.all(np.abs(log['u']) <= 10.0)
    theta = np.degrees(log['theta'])
    assert -5.0 < theta.min() and theta.max() < 35.0
    tracking = log['t'] > log['t'][0] + 3.0
    max_error = np.degrees(np.nanmax(np.abs(log['error'][tracking])))
    print(f'real time across two hosts: {published} samples published, all recorded; '
          f'control period p50 {np.median(period) * 1e3:.3f} ms, controller latency p50 '
          f'{np.median(log["latency"]) * 1e3:.3f} ms, max |e| after 3 s {max_error:.3f} '
          f'deg; the bridge dropped {statuses[-1].late} late samples, dead-man events '
          f'{statuses[-1].deadman_events}')


def test_without_multicast_and_without_static_peers_the_hosts_do_not_find_each_other(
        unicast_hosts, tmp_path):
    # The control for the static-peers run: the same routed hosts with SUBNET discovery
    # only. The multicast stops at the router: the plant never sees the controller and the
    # trajectory, so tick 0 never goes out.
    hosts, logs = unicast_hosts, tmp_path / 'logs'
    g = graph.Graph()
    try:
        for ns in (hosts.rig, hosts.control):
            env = {**hosts.environment(ns), 'ROS_AUTOMATIC_DISCOVERY_RANGE': 'SUBNET'}
            del env['ROS_STATIC_PEERS']
            if ns == hosts.control:
                g.start('controller', hosts.command(ns, graph.node_command(
                    'controller', {'law': 'vdc'}, use_sim_time=True), env), logs)
                g.start('trajectory', hosts.command(ns, graph.node_command(
                    'trajectory', {'duration': 1.0}, use_sim_time=True), env), logs)
            else:
                g.start('plant', hosts.command(ns, graph.node_command(
                    'plant', {'sim.duration': 1.0}), env), logs)
        time.sleep(8.0)
        assert g.processes['plant'].poll() is None, g.tail('plant')
    finally:
        g.stop()
    log = g.logs['plant'].read_text(errors='replace')
    assert 'waiting for: controller' in log and 'trajectory' in log, log
    assert 'run complete' not in log, log
