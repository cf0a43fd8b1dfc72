"""Round trip between two processes, executor by executor: what each costs per message.

``ping`` publishes a std_msgs/Float64 on ``ping`` and waits for its echo on ``pong``; the
echo process spins the same kind of executor. Side by side in one run: rclpy's
SingleThreadedExecutor, the suite's LeanExecutor (``vdc_ros_common.lean_executor``), and a
bare loop over one rcl wait set with the single subscription (the floor: no timers, no
services, no dispatch). Both nodes are ordinary rclpy nodes (parameter services
included). Reports the round trip's p50 / p99 and the ping process's CPU per round trip.

    tools/rosenv .venv/bin/python bench/bench_pingpong.py
"""

from __future__ import annotations

import subprocess
import sys
import time

KINDS = ('single', 'lean', 'bare')
ROUND_TRIPS = 10_000


def run_role(role: str, kind: str, n: int) -> None:
    """One side of the ping-pong (``ping`` prints its figures and exits)."""
    import rclpy
    from rclpy.impl.implementation_singleton import rclpy_implementation as _rclpy
    from rclpy.node import Node
    from rclpy.qos import QoSProfile, ReliabilityPolicy
    from std_msgs.msg import Float64

    from vdc_ros_common.lean_executor import LeanExecutor

    qos = QoSProfile(depth=100, reliability=ReliabilityPolicy.RELIABLE)
    rclpy.init()
    node = Node(f'{role}_{kind}')
    out_topic, in_topic = ('ping', 'pong') if role == 'ping' else ('pong', 'ping')
    pub = node.create_publisher(Float64, out_topic, qos)
    times: list[float] = []
    state = {'t0': 0.0, 'cpu0': 0.0, 'wall0': 0.0}
    msg = Float64()

    def report_and_exit() -> None:
        wall = time.perf_counter() - state['wall0']
        cpu = time.process_time() - state['cpu0']
        times.sort()
        p50, p99 = times[len(times) // 2], times[int(len(times) * 0.99)]
        print(f'  {kind:>6s}  {p50 * 1e6:8.1f} {p99 * 1e6:8.1f}  {n / wall:8.0f}  '
              f'{cpu / n * 1e6:10.1f}', flush=True)
        import os

        os._exit(0)

    def on_message(m: Float64) -> None:
        if role == 'pong':
            pub.publish(m)
            return
        times.append(time.perf_counter() - state['t0'])
        if len(times) >= n:
            report_and_exit()
        state['t0'] = time.perf_counter()
        msg.data = float(len(times))
        pub.publish(msg)

    sub = node.create_subscription(Float64, in_topic, on_message, qos)
    while pub.get_subscription_count() < 1 or sub.get_publisher_count() < 1:
        rclpy.spin_once(node, timeout_sec=0.05)
    time.sleep(0.5)
    state['cpu0'], state['wall0'] = time.process_time(), time.perf_counter()
    if role == 'ping':
        state['t0'] = time.perf_counter()
        pub.publish(msg)
    if kind == 'bare':
        ws = _rclpy.WaitSet(1, 0, 0, 0, 0, 0, node.context.handle)
        while True:
            ws.clear_entities()
            ws.add_subscription(sub.handle)
            ws.wait(1_000_000_000)
            taken = sub.handle.take_message(Float64, False)
            if taken is not None:
                on_message(taken[0])
    executor = (LeanExecutor() if kind == 'lean'
                else rclpy.executors.SingleThreadedExecutor())
    executor.add_node(node)
    executor.spin()


def main() -> int:
    print(f'ping-pong between two processes, std_msgs/Float64, {ROUND_TRIPS} round trips')
    print('    kind  rtt p50  rtt p99 [us]  trips/s  ping CPU/trip [us]')
    for kind in KINDS:
        echo = subprocess.Popen([sys.executable, __file__, 'pong', kind],
                                stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        try:
            time.sleep(0.5)
            subprocess.run([sys.executable, __file__, 'ping', kind], timeout=120, check=True)
        finally:
            echo.kill()
            echo.wait()
    return 0


if __name__ == '__main__':
    if len(sys.argv) == 3:
        run_role(sys.argv[1], sys.argv[2], ROUND_TRIPS)
    else:
        sys.exit(main())
