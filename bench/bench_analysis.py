"""Analysis throughput in messages/s on a 120 s, 1 kHz bag, against a plain AnyReader loop.

The bag is the offline experiment's vdc_bsi run written as a lock-step bag (six topics,
720 000 messages). Both passes read it from the page cache in the same run: the baseline
deserialises every message with ``rosbags.highlevel.AnyReader``; the analysis reads the
three topics it needs and computes every metric of ``vdc_experiments.analyze``.
"""

import sys
import tempfile
import time
from pathlib import Path

from rosbags.highlevel import AnyReader

from hydraulic_plant_sim import HydraulicPlant
from vdc_bags import bagio, synthetic
from vdc_controller.registry import make_law
from vdc_experiments import analyze, closed_loop, config

DURATION = 120.0


def main() -> int:
    law = make_law('vdc_bsi', config.controller_parameters(), 1e-3)
    profile = config.reference_profile()
    plant = HydraulicPlant(config.plant_params(), theta0=profile(0.0)[0], period=law.period)
    log = closed_loop.run(law, plant, profile, DURATION)
    with tempfile.TemporaryDirectory() as tmp:
        bag = synthetic.write_run(log, Path(tmp) / 'vdc_bsi')
        total = sum(bagio.topic_counts(bag).values())
        start = time.perf_counter()
        with AnyReader([bag]) as reader:
            n = 0
            for conn, _, raw in reader.messages():
                reader.deserialize(raw, conn.msgtype)
                n += 1
        baseline = time.perf_counter() - start
        start = time.perf_counter()
        entry = analyze.run_metrics(bagio.read_run(bag))
        ours = time.perf_counter() - start
    print(f'bag: {DURATION:g} s at 1 kHz, {total} messages on 6 topics')
    print(f'  AnyReader loop, deserialise all: {baseline:6.2f} s  {n / baseline:9.0f} msg/s')
    print(f'  analysis (3 topics + metrics):   {ours:6.2f} s  {total / ours:9.0f} msg/s of bag '
          f'(ratio to baseline {baseline / ours:.2f})')
    print(f"  steady max|e| {entry['steady_max_abs_error_deg']:.3f} deg, mu {entry['mu_s']:.4f} s")
    return 0


if __name__ == '__main__':
    sys.exit(main())
