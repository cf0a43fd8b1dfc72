"""The hardware bridge's added latency, next to the simulator path, in one run.

One bridge process (real time) and one simulator node (real time, namespace /sim) run at
the same time. This process plays the I/O target over UDP and a probe node over DDS:

* bridge in: SAMPLE datagram sent (counts = 100 + k mod 500) -> that Encoder received;
* simulator in: the simulator publishes Encoder (stamped with the wall clock) -> received;
* bridge out: ValveCommand k published by the probe -> COMMAND datagram k received;
* DDS hop: the same ValveCommand -> received by the probe's own subscription.

The bridge's added latency is its path minus the DDS hop of the same direction. Prints
p50 and p99 of each [ms] and the ratios.
"""

import socket
import sys
import tempfile
import threading
import time
from pathlib import Path

import numpy as np

from vdc_bringup import graph
from vdc_hardware_bridge.calibration import Calibration
from vdc_hardware_bridge.protocol import Command, decode, encode_sample
from vdc_interfaces.msg import Encoder, ValveCommand
from vdc_testing.ports import session_pair
from vdc_testing.probe_node import Probe, Stream

DURATION = 10.0
RATE = 500.0  # [Hz] each direction
PORTS = session_pair(120)


def pct(values: list[float]) -> tuple[float, float]:
    a = np.asarray(values) * 1e3
    return float(np.percentile(a, 50)), float(np.percentile(a, 99))


def main() -> int:
    codes = Calibration().pressure_codes(100e5, 45e5, 35e5)
    sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    sock.bind(('127.0.0.1', PORTS[1]))
    sock.settimeout(0.1)
    received_cmd: dict[float, float] = {}
    running = True

    def receive() -> None:
        while running:
            try:
                data, _ = sock.recvfrom(256)
            except (TimeoutError, OSError):
                continue
            msg = decode(data)
            if isinstance(msg, Command) and msg.voltage != 0.0:
                received_cmd.setdefault(round(msg.voltage, 4), time.monotonic())

    thread = threading.Thread(target=receive, daemon=True)
    thread.start()
    with tempfile.TemporaryDirectory() as tmp:
        g = graph.Graph()
        g.start('bridge', graph.node_command('bridge', {
            'mode': 'realtime', 'local_port': PORTS[0], 'target_port': PORTS[1],
            'safety.command_timeout': 0.5}), Path(tmp))
        # Alone in /sim: its start gate waits for the probe's encoder subscription only.
        g.start('plant', graph.node_command('plant', {
            'mode': 'realtime', 'sim.duration': 0.0,
            'sim.required_subscribers': ['encoder=1']}, ros_args=['-r', '__ns:=/sim']),
            Path(tmp))
        probe = Probe(watch=('encoder', 'valve_command'))
        sim_in: list[float] = []

        def on_sim(msg: Encoder) -> None:
            stamp = msg.header.stamp.sec + msg.header.stamp.nanosec * 1e-9
            sim_in.append(time.time() - stamp)

        probe.node.create_subscription(Encoder, '/sim/encoder', on_sim, 1000)
        probe.wait_for_subscribers('valve_command')
        sent_sample: dict[int, list[float]] = {}
        sent_cmd: dict[float, float] = {}

        def send(k: int) -> None:
            counts = 100 + k % 500  # 8.8..52.7 deg: inside the soft limits (no latch)
            sent_sample.setdefault(counts, []).append(time.monotonic())
            sock.sendto(encode_sample(1, k, int(time.monotonic() * 1e6), counts, *codes),
                        ('127.0.0.1', PORTS[0]))
            v = round(1.0 + (k % 8000) * 1e-3, 4)
            sent_cmd[v] = time.monotonic()
            probe.pub['valve_command'].publish(ValveCommand(voltage=v))

        time.sleep(2.0)
        stream = Stream(send, 1.0 / RATE)
        time.sleep(DURATION)
        stream.stop()
        time.sleep(0.5)
        running = False
        # Each count value recurs once a second: a message answers its latest send before it.
        bridge_in = [t - max(s for s in sent_sample[m.counts] if s <= t)
                     for t, m in probe.rx['encoder'].items
                     if any(s <= t for s in sent_sample.get(m.counts, ()))]
        hop_out = [t - sent_cmd[round(m.voltage, 4)] for t, m in probe.rx['valve_command'].items
                   if round(m.voltage, 4) in sent_cmd]
        bridge_out = [received_cmd[v] - sent_cmd[v] for v in sent_cmd if v in received_cmd]
        probe.close()
        g.stop()
    thread.join(timeout=1.0)
    rows = {'bridge in (datagram -> Encoder)': bridge_in,
            'simulator in (publish -> Encoder)': sim_in,
            'bridge out (ValveCommand -> datagram)': bridge_out,
            'DDS hop out (ValveCommand -> subscriber)': hop_out}
    print(f'bridge latency, {DURATION:g} s at {RATE:g} Hz each way, loopback, real time')
    figures = {}
    for name, values in rows.items():
        if not values:
            print(f'  {name}: no samples')
            return 1
        p50, p99 = pct(values)
        figures[name] = (p50, p99)
        if name.startswith('bridge out'):
            print(f'  commands forwarded: {len(values)} of {len(sent_cmd)} '
                  '(real-time queue depth 1: the newest is forwarded)')
        print(f'  {name:44s} p50 {p50:6.3f} ms  p99 {p99:6.3f} ms  ({len(values)} samples)')
    bi = figures['bridge in (datagram -> Encoder)']
    si = figures['simulator in (publish -> Encoder)']
    bo, ho = (figures['bridge out (ValveCommand -> datagram)'],
              figures['DDS hop out (ValveCommand -> subscriber)'])
    print(f'  added by the bridge, in:  p50 {bi[0] - si[0]:+.3f} ms, p99 {bi[1] - si[1]:+.3f} ms '
          f'(ratio p50 {bi[0] / si[0]:.2f})')
    print(f'  added by the bridge, out: p50 {bo[0] - ho[0]:+.3f} ms, p99 {bo[1] - ho[1]:+.3f} ms '
          f'(ratio p50 {bo[0] / ho[0]:.2f})')
    return 0


if __name__ == '__main__':
    sys.exit(main())
