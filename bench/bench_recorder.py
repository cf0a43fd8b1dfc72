"""Recorder throughput without loss, against the mcap-ros2-support writer, in one run.

1. End to end: a publisher process sends ControllerStatus messages (the largest message of
   the suite) over Fast DDS, reliable, paced at a target rate; the recorder node writes
   them; the bag is read back and every message must be there, in order. The rate is
   doubled from 1000 msg/s until messages are lost, then bisected three times between the
   last lossless rate and the first lossy one: the last lossless rate is the figure. Each
   rate runs 3 s of messages (at least 3000, at most 100000). Idle, then under the
   background load of ``vdc_testing.load``, then under the load at the rig's priorities:
   the recorder with ``config/realtime.yaml`` (nice -10, as the launch file's
   ``realtime:=true``) and the publisher at SCHED_FIFO 50 (the controller's), first with
   the kernel's default socket buffers (Fast DDS's builtin UDPv4, no profile), then with
   config/dds.env's (the suite's: 4 MiB), in one run.
2. Writers alone, same messages from memory: rosbags' writer (what the recorder uses) and
   mcap_ros2.writer (the baseline), each writing N messages to an MCAP file.
"""

import os
import subprocess
import sys
import tempfile
import textwrap
import time
from pathlib import Path

from vdc_bags import bagio
from vdc_bringup import graph
from vdc_testing.load import BackgroundLoad

N = 20000
PUBLISHER = textwrap.dedent("""
    import sys, time, rclpy
    from vdc_interfaces.msg import ControllerStatus
    from vdc_ros_common import topics
    n = int(sys.argv[1])
    rate = float(sys.argv[2])
    rclpy.init()
    node = rclpy.create_node('blaster')
    pub = node.create_publisher(ControllerStatus, 'controller_status', topics.DATA_QOS)
    while pub.get_subscription_count() < 1:
        rclpy.spin_once(node, timeout_sec=0.05)
    time.sleep(1.0)
    msg = ControllerStatus()
    t0 = time.perf_counter()
    for k in range(n):
        msg.tick = k
        pub.publish(msg)
        if k % 20 == 19:
            delay = t0 + (k + 1) / rate - time.perf_counter()
            if delay > 0:
                time.sleep(delay)
    print(time.perf_counter() - t0, flush=True)
    time.sleep(3.0)
""")


RIG_PUBLISHER_PRIORITY = 50  # [-] SCHED_FIFO of the controller (config/realtime.yaml)


def fifo_allowed() -> bool:
    """SCHED_FIFO may be set here (root, CAP_SYS_NICE or an rtprio limit)."""
    return subprocess.run([*graph.fifo_prefix(1), 'true'], capture_output=True).returncode == 0


def end_to_end(tmp: Path, rate: float, n: int, rig: bool = False) -> tuple[float, int, bool]:
    """(achieved publish rate, messages recorded, in order) at a target rate [msg/s].

    ``rig``: the recorder at its config/realtime.yaml priority, the publisher at the
    controller's.
    """
    bag = tmp / f'e2e_{rate:.0f}'
    g = graph.Graph()
    g.start('recorder', graph.node_command('recorder', {'output': str(bag)}, realtime=rig),
            tmp / f'logs_{rate:.0f}')
    time.sleep(1.5)
    chrt = graph.fifo_prefix(RIG_PUBLISHER_PRIORITY if rig else 0)
    try:
        pub = subprocess.run([*chrt, sys.executable, '-c', PUBLISHER, str(n), str(rate)],
                             capture_output=True, text=True, check=True)
    finally:
        g.stop()  # also when the publisher fails: no recorder left running
    publish_time = float(pub.stdout.split()[0])
    ticks = [m.tick for _, m in bagio.topic_messages(bag, 'controller_status')]
    return n / publish_time, len(ticks), ticks == list(range(n))


def writers(tmp: Path) -> tuple[float, float]:
    from mcap_ros2.writer import Writer as McapRos2Writer
    from rclpy.serialization import serialize_message
    from rosbags.rosbag2 import StoragePlugin, Writer
    from rosbags.typesys import Stores, get_types_from_msg, get_typestore

    from vdc_bags.recorder_node import msg_definition
    from vdc_interfaces.msg import ControllerStatus

    msgtype = 'vdc_interfaces/msg/ControllerStatus'
    definition = msg_definition(msgtype)
    store = get_typestore(Stores.ROS2_JAZZY)
    store.register(get_types_from_msg(definition, msgtype))
    raw = serialize_message(ControllerStatus())
    writer = Writer(tmp / 'rosbags', version=9, storage_plugin=StoragePlugin.MCAP)
    writer.open()
    conn = writer.add_connection('/controller_status', msgtype, typestore=store)
    t0 = time.perf_counter()
    for k in range(N):
        writer.write(conn, k, raw)
    writer.close()
    rosbags_rate = N / (time.perf_counter() - t0)

    rule = '=' * 80
    full = (f'{definition}\n{rule}\nMSG: std_msgs/Header\n'
            f'{msg_definition("std_msgs/msg/Header")}\n{rule}\nMSG: builtin_interfaces/Time\n'
            f'{msg_definition("builtin_interfaces/msg/Time")}')
    msg = {'header': {'stamp': {'sec': 0, 'nanosec': 0}, 'frame_id': ''},
           'theta_b': [0.0] * 3, 'estimates': [0.0] * 11}
    with open(tmp / 'baseline.mcap', 'wb') as f:
        w = McapRos2Writer(f)
        schema = w.register_msgdef(msgtype, full)
        t0 = time.perf_counter()
        for k in range(N):
            w.write_message('/controller_status', schema, msg, log_time=k, publish_time=k)
        w.finish()
        mcap_rate = N / (time.perf_counter() - t0)
    return rosbags_rate, mcap_rate


GOAL = 20000.0  # [msg/s] the recorder's goal


#: The kernel's default socket buffers: Fast DDS's builtin UDP transport without the
#: suite's profile (config/fastdds.xml).
DEFAULT_BUFFERS = {'FASTRTPS_DEFAULT_PROFILES_FILE': None, 'FASTDDS_BUILTIN_TRANSPORTS': 'UDPv4'}


def ladder(tmp: Path, rig: bool = False, environment: dict[str, str | None] | None = None
           ) -> tuple[list[tuple[float, float, int, int, bool]], float]:
    """Double the rate until a loss, then bisect three times; (rows, best lossless rate).

    ``environment``: variables set (None: removed) for the recorder and the publisher of this
    ladder (default: the environment's, config/dds.env through tools/rosenv).
    """
    saved = set_environment(environment or {})
    try:
        return _ladder(tmp, rig)
    finally:
        set_environment(saved)


def set_environment(values: dict[str, str | None]) -> dict[str, str | None]:
    """Set each variable (None: remove it); return the values they had before."""
    before = {name: os.environ.get(name) for name in values}
    for name, value in values.items():
        if value is None:
            os.environ.pop(name, None)
        else:
            os.environ[name] = value
    return before


def _ladder(tmp: Path, rig: bool) -> tuple[list[tuple[float, float, int, int, bool]], float]:
    tmp.mkdir(parents=True, exist_ok=True)
    rows: list[tuple[float, float, int, int, bool]] = []
    best = 0.0

    def lossless(rate: float) -> bool:
        n = int(min(max(rate * 3.0, 3000), 100000))
        achieved, got, ordered = end_to_end(tmp, rate, n, rig)
        rows.append((rate, achieved, got, n, ordered))
        return got == n and ordered

    rate, good, bad = 1000.0, 0.0, None
    while rate <= 64000.0:
        if not lossless(rate):
            bad = rate
            break
        good, best = rate, rows[-1][1]
        rate *= 2.0
    for _ in range(3 if bad is not None else 0):
        middle = 0.5 * (good + bad)
        if lossless(middle):
            good, best = middle, rows[-1][1]
        else:
            bad = middle
    return rows, best


def main() -> int:
    results = {}
    load = BackgroundLoad(duration=900.0)
    with tempfile.TemporaryDirectory() as tmp:
        results['idle'] = ladder(Path(tmp) / 'idle')
        with load:
            results['under load'] = ladder(Path(tmp) / 'load')
            if fifo_allowed():
                results['under load, rig priorities, default socket buffers'] = ladder(
                    Path(tmp) / 'rig_default', rig=True, environment=DEFAULT_BUFFERS)
                results['under load, rig priorities'] = ladder(Path(tmp) / 'rig', rig=True)
            else:
                print('SCHED_FIFO refused here: no row at the rig priorities')
        rosbags_rate, mcap_rate = writers(Path(tmp))
    print('recorder end to end, ControllerStatus over Fast DDS (reliable), paced publisher, '
          f'3 s per rate; load = {load.describe()}:')
    for where, (rows, best) in results.items():
        print(f'  {where}:')
        for rate, achieved, got, n, ordered in rows:
            status = 'no loss, in order' if got == n and ordered else f'{n - got} LOST'
            print(f'    target {rate:7.0f} msg/s: achieved {achieved:7.0f} msg/s, '
                  f'recorded {got}/{n} ({status})')
        verdict = 'met' if best >= GOAL else 'NOT met'
        print(f'    throughput without loss: {best:.0f} msg/s (goal {GOAL:.0f}: {verdict}, '
              f'ratio {best / GOAL:.2f}; lock-step at 1 kHz needs 6000)')
    idle, loaded = results['idle'][1], results['under load'][1]
    print(f'  under load / idle = {loaded / idle:.2f}' if idle else '')
    print(f'writers alone, same message, {N} from memory:')
    print(f"  rosbags Writer (the recorder's): {rosbags_rate:9.0f} msg/s")
    print(f'  mcap_ros2 Writer (baseline):      {mcap_rate:9.0f} msg/s  '
          f'(rosbags / mcap_ros2 = {rosbags_rate / mcap_rate:.2f})')
    print(f'  end to end without loss (idle) / mcap_ros2 writer = {idle / mcap_rate:.2f}')
    return 0


if __name__ == '__main__':
    sys.exit(main())
