"""A law added as a plug-in runs in the lock-step node graph, with no change to any node.

The toy P law (``src/vdc_controller/test/plugins/toy_law.py``) is loaded by the controller
node from its ``plugins`` parameter; the graph's processes inherit PYTHONPATH, extended here
by the plug-in directory. The recorded status must name the law and carry its terms.

Needs the built workspace and the ROS environment (``make test`` provides both).
"""

import math
import os
from pathlib import Path

import numpy as np
import pytest

if not os.environ.get('CI'):
    # Outside CI, a checkout without ROS skips these; in CI a missing ROS is a failure.
    pytest.importorskip('rclpy', reason='needs ROS 2: run through make test')

from vdc_bags import bagio  # noqa: E402
from vdc_bringup import graph  # noqa: E402

pytestmark = pytest.mark.ros
PLUGINS = Path(__file__).resolve().parents[2] / 'vdc_controller' / 'test' / 'plugins'
DURATION = 2.0
TICKS = int(DURATION / 1e-3)


@pytest.fixture(scope='module')
def bag(tmp_path_factory):
    tmp = tmp_path_factory.mktemp('toy_law')
    path = tmp / 'toy_p'
    with pytest.MonkeyPatch.context() as mp:
        mp.setenv('PYTHONPATH', os.pathsep.join(
            p for p in (os.environ.get('PYTHONPATH', ''), str(PLUGINS)) if p))
        g = graph.start_lockstep('toy_p', DURATION, tmp / 'logs', path,
                                 controller_params={'plugins': ['toy_law']})
        try:
            assert g.wait('plant', timeout=graph.RUN_TIMEOUT) == 0, g.tail('plant')
        finally:
            codes = g.stop()
    assert all(code == 0 for code in codes.values()), (codes, {
        name: g.tail(name, 40) for name, code in codes.items() if code != 0})
    return path


def test_status_names_the_plug_in_law_and_its_terms(bag):
    status = [m for _, m in bagio.topic_messages(bag, 'controller_status')]
    assert len(status) == TICKS
    for m in status:
        assert m.law == 'toy_p' and m.variant == ''
        assert list(m.term_names) == ['p_term', 'velocity_difference']
        assert list(m.term_units) == ['V', 'rad/s']
        assert not m.law_held
        # u = k_P e below the clamp: the published term is the command.
        assert m.term_values[0] == pytest.approx(m.command, abs=1e-12) or m.saturated
        assert m.command_before_inverse == m.command


def test_the_plug_in_law_tracks_the_sine(bag):
    log = bagio.read_run(bag)
    assert len(log) == TICKS
    assert np.all(np.isnan(log.theta_b1))  # the toy law has no backlash-inverse terms
    after = log.t >= 0.5
    error_deg = np.degrees(np.abs(log.error[after]))
    # Offline the same law stays within 3.3 deg of the thesis sine (test_registry.py).
    assert np.max(error_deg) < 5.0
    assert math.isfinite(float(np.max(np.abs(log.u))))
    assert np.ptp(log.theta_d[after]) > 0.0 and np.ptp(log.theta[after]) > 0.0
