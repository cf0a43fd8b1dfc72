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


def test_every_launched_node_gets_common_yaml_first():
    nodes = calls(launch_tree(), 'Node')
    assert len(nodes) == 5  # recorder, controller, trajectory, plant, bridge
    for node in nodes:
        params = next(k.value for k in node.keywords if k.arg == 'parameters')
        assert isinstance(params.elts[0], ast.Name) and params.elts[0].id == 'common', (
            ast.unparse(node))


def test_launch_law_argument_lists_the_registry():
    tree = launch_tree()
    law = next(c for c in calls(tree, 'DeclareLaunchArgument')
               if isinstance(c.args[0], ast.Constant) and c.args[0].value == 'law')
    description = next(k.value for k in law.keywords if k.arg == 'description')
    assert 'registry.names()' in ast.unparse(description)
