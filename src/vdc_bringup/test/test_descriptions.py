"""Every declared parameter of every node has a description for a user, not a work note.

The nodes are built with rclpy, each with its parameter files as the launchers give them,
and every descriptor is read back through ``describe_parameter`` (what ``ros2 param
describe`` shows).
"""

import os
import re

import pytest

if not os.environ.get('CI'):
    pytest.importorskip('rclpy', reason='needs ROS 2: run through make test')

import rclpy  # noqa: E402

from vdc_common.param_files import CONFIG_DIR  # noqa: E402

pytestmark = pytest.mark.ros
#: A reference to a tracker entry or a work session: never in a description.
NOTE = re.compile(r'\b([Ii]ssue|stop) #?[0-9]+|\b(first|second|third|fourth|fifth|sixth|'
                  r'seventh|eighth|ninth|tenth|eleventh) stop\b')


def nodes() -> dict[str, tuple[type, list[str]]]:
    from hydraulic_plant_sim.plant_node import PlantSimNode
    from trajectory_gen.trajectory_node import TrajectoryNode
    from vdc_bags.recorder_node import RecorderNode
    from vdc_controller.controller_node import ControllerNode
    from vdc_hardware_bridge.bridge_node import BridgeNode

    def files(*names: str) -> list[str]:
        return [arg for n in names for arg in ('--params-file', str(CONFIG_DIR / n))]

    return {
        'plant': (PlantSimNode, files('plant.yaml', 'common.yaml')),
        'trajectory': (TrajectoryNode, files('trajectory.yaml', 'common.yaml')),
        'controller': (ControllerNode, files('controller.yaml', 'common.yaml')),
        'recorder': (RecorderNode, []),
        'bridge': (BridgeNode, [*files('bridge.yaml', 'common.yaml'), '-p', 'autostart:=false']),
    }


def repeated(text: str) -> list[str]:
    """Clauses, or runs of four words, that the text says twice."""
    clauses = [c.strip().lower() for c in re.split(r'[;:]', text) if c.strip()]
    twice = sorted({c for c in clauses if clauses.count(c) > 1})
    words = re.findall(r'[\w.|/]+', text.lower())
    runs = [' '.join(words[i:i + 4]) for i in range(len(words) - 3)]
    return twice + sorted({r for r in runs if runs.count(r) > 1})


def descriptions(name: str, extra: list[str] = ()) -> dict[str, str]:  # type: ignore[assignment]
    """{parameter: description} of the node ``name``, as ``ros2 param describe`` shows them."""
    cls, args = nodes()[name]
    rclpy.init(args=['--ros-args', *args, *extra])
    try:
        node = cls()
        try:
            names = node.list_parameters([], 0).names  # 0: every depth
            return {n: node.describe_parameter(n).description for n in names}
        finally:
            node.destroy_node()
    finally:
        rclpy.shutdown()


@pytest.mark.parametrize('name', ['plant', 'trajectory', 'controller', 'recorder', 'bridge'])
def test_every_parameter_description_is_free_of_notes_and_repeats(name, tmp_path):
    extra = ['-p', f'output:={tmp_path / "bag"}'] if name == 'recorder' else []
    described = descriptions(name, extra)
    assert len(described) > 3, described
    bad = {n: t for n, t in described.items() if NOTE.search(t) or repeated(t)}
    assert bad == {}, bad


def test_the_law_parameter_says_what_it_is_once():
    from vdc_controller import registry

    text = descriptions('controller')['law']
    assert text.count(' | '.join(registry.names())) == 1, text
    assert 'issue' not in text and 'node parameter' not in text, text
