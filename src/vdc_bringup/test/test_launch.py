"""The launch file's logic without ``launch``: what it derives, and that it derives it.

``launch`` and ``launch_ros`` cannot be installed here, so the launch file keeps its logic in
pure functions of ``vdc_bringup.graph`` (tested here, and used by the graph launcher) and
the file itself is checked as Python source.
"""

import ast
from pathlib import Path

import pytest

from vdc_bringup import graph

LAUNCH = Path(__file__).resolve().parents[1] / 'launch' / 'thesis_experiment.launch.py'


def test_required_subscribers_follow_record():
    # With the recorder: it adds a subscriber on each data topic and two on /clock (its
    # time source and its subscription).
    assert graph.required_subscribers(True) == [
        'encoder=2', 'pressures=2', 'valve_command=2', 'reference=2', 'controller_status=1',
        '/clock=5']
    # Without it, nothing waits for a recorder that never comes.
    assert graph.required_subscribers(False) == [
        'encoder=1', 'pressures=1', 'valve_command=1', 'reference=1', 'controller_status=0',
        '/clock=3']


@pytest.mark.parametrize('text, record', [
    ('true', True), ('True', True), ('1', True), ('false', False), ('FALSE', False),
    ('0', False), (' false ', False)])
def test_launch_reads_record_as_ifcondition_does(text, record):
    assert graph.launch_bool('record', text) is record
    assert graph.launch_required_subscribers(text) == graph.required_subscribers(record)


def test_a_bad_record_argument_is_named():
    with pytest.raises(ValueError, match="record:='maybe': must be true or false"):
        graph.launch_required_subscribers('maybe')


def launch_tree() -> ast.Module:
    return ast.parse(LAUNCH.read_text(), filename=str(LAUNCH))


def calls(tree: ast.AST, name: str) -> list[ast.Call]:
    return [n for n in ast.walk(tree) if isinstance(n, ast.Call)
            and getattr(n.func, 'id', getattr(n.func, 'attr', None)) == name]


def test_launch_file_derives_required_subscribers_from_record():
    tree = launch_tree()
    compile(tree, str(LAUNCH), 'exec')  # valid Python for ros2 launch
    source = LAUNCH.read_text()
    assert 'from vdc_bringup.graph import launch_required_subscribers' in source
    derived = calls(tree, 'launch_required_subscribers')
    assert len(derived) == 1
    # ... from the record launch argument, read at launch time (OpaqueFunction).
    arg = derived[0].args[0]
    assert isinstance(arg, ast.Call) and arg.func.attr == 'perform'
    assert arg.func.value.args[0].value == 'record'
    assert calls(tree, 'OpaqueFunction')
    assert "'encoder=2'" not in source and "'/clock=5'" not in source  # nothing hard-coded


def parameter_order(node: ast.Call) -> list[str]:
    """The kinds of a launched node's parameter sources, in order: file, common, values."""
    params = next(k.value for k in node.keywords if k.arg == 'parameters')
    kinds = []
    for element in params.elts:
        if isinstance(element, ast.Name) and element.id == 'common':
            kinds.append('common')
        elif isinstance(element, ast.Call) and ast.unparse(element).startswith('os.path.join'):
            kinds.append('file')
        else:
            kinds.append('values')
    return kinds


def test_every_launched_node_gets_common_yaml_after_its_file_and_before_its_values():
    nodes = calls(launch_tree(), 'Node')
    assert len(nodes) == 5  # recorder, controller, trajectory, plant, bridge
    for node in nodes:
        kinds = parameter_order(node)
        assert kinds.count('common') == 1, ast.unparse(node)
        common = kinds.index('common')
        assert all(k == 'file' for k in kinds[:common]), ast.unparse(node)
        assert all(k == 'values' for k in kinds[common + 1:]), ast.unparse(node)


def resolved(args: list[str], node_name: str, defaults: dict) -> dict:
    """The values rcl gives a node named ``node_name`` started with ``--ros-args args``."""
    rclpy = pytest.importorskip('rclpy')
    context = rclpy.Context()
    rclpy.init(args=['test', '--ros-args', *args], context=context)
    try:
        node = rclpy.create_node(node_name, context=context)
        values = {name: node.declare_parameter(name, default).value
                  for name, default in defaults.items()}
        node.destroy_node()
    finally:
        rclpy.shutdown(context=context)
    return values


CONTROLLER_DEFAULTS = {'law': 'none', 'mode': 'none', 'control_period': 0.0, 'vdc.k_v': 0.0}


@pytest.mark.ros
def test_the_launch_order_lets_the_launch_values_win_under_rcl(tmp_path):
    """The controller's parameter list, as the launch file orders it, resolved by rcl itself.

    launch_ros writes a dict of values to a temporary file under ``/**``; it is reproduced
    here, since launch_ros is not installed.
    """
    yaml = pytest.importorskip('yaml')
    node = next(n for n in calls(launch_tree(), 'Node')
                if any(k.arg == 'name' and k.value.value == 'vdc_controller'
                       for k in n.keywords))
    config = graph.config.CONFIG_DIR
    args = []
    for kind in parameter_order(node):
        if kind == 'file':
            path = config / 'controller.yaml'
        elif kind == 'common':
            path = config / 'common.yaml'
        else:
            path = tmp_path / f'launch_params_{len(args)}.yaml'
            path.write_text(yaml.safe_dump(
                {'/**': {'ros__parameters': {'law': 'pid', 'mode': 'realtime'}}}))
        args += ['--params-file', str(path)]
    values = resolved(args, 'vdc_controller', CONTROLLER_DEFAULTS)
    file_values = graph.config.controller_parameters()
    assert values['law'] == 'pid'  # the launch argument beats controller.yaml's law
    assert values['mode'] == 'realtime'  # and common.yaml's mode
    assert values['control_period'] == graph.config.common_parameters()['control_period']
    assert values['vdc.k_v'] == file_values['vdc.k_v']  # the node's own file still applies


@pytest.mark.ros
def test_the_command_line_order_lets_p_win_under_rcl():
    """graph.node_command's order: -p beats the files; the opposite order would not."""
    config = graph.config.CONFIG_DIR
    node_file = ['--params-file', str(config / 'controller.yaml')]
    common = ['--params-file', str(config / 'common.yaml')]
    override = ['-p', 'law:=pid']
    good = resolved(node_file + common + override, 'vdc_controller', CONTROLLER_DEFAULTS)
    assert good['law'] == 'pid' and good['mode'] == 'lockstep'
    bad = resolved(common + node_file + override, 'vdc_controller', CONTROLLER_DEFAULTS)
    assert bad['law'] == graph.config.controller_parameters()['law'] != 'pid'
    command = graph.node_command('controller', {'law': 'pid'})
    files = [command[i + 1] for i, a in enumerate(command) if a == '--params-file']
    assert [Path(f).name for f in files] == ['controller.yaml', 'common.yaml']


def test_launch_law_argument_lists_the_registry():
    tree = launch_tree()
    law = next(c for c in calls(tree, 'DeclareLaunchArgument')
               if isinstance(c.args[0], ast.Constant) and c.args[0].value == 'law')
    description = next(k.value for k in law.keywords if k.arg == 'description')
    assert 'registry.names()' in ast.unparse(description)
