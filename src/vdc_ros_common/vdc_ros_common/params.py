"""Parameter declaration with descriptors, and validation with a clear, named error.

``declare_tree`` declares every entry of a (flat, dotted) defaults mapping with a
descriptor, reads the values given by ``--params-file`` or ``-p``, and returns them as a
flat dict. A wrong type is reported as ``ParameterError`` naming the parameter. The
package's own ``validate()`` checks the values; ``run_node`` turns any ``ValueError`` into
a logged fatal error and exit code 2, so a bad value stops the node with a message that
names the parameter.

At run time, ``validate_changes`` routes every ``set_parameters`` request through the same
validation: the node's ``apply`` builds its configuration from the candidate values exactly
as at start-up and raises the same error for a bad one, which is returned to the caller as
the refusal reason; the old values stay in force. Parameters that describe the structure
of a node (its mode, its period) are declared read-only.
"""

from __future__ import annotations

import copy
import math
import re
from collections.abc import Callable, Collection, Mapping
from typing import Any

from rcl_interfaces.msg import (
    FloatingPointRange,
    IntegerRange,
    ParameterDescriptor,
    ParameterType,
    SetParametersResult,
)
from rclpy.exceptions import InvalidParameterTypeException, ParameterException
from rclpy.node import Node
from rclpy.parameter import Parameter

from vdc_common.modes import Mode, ModeError
from vdc_common.param_files import parameter_sources
from vdc_common.ranges import Range
from vdc_common.realtime import (
    CPU_LATENCY_MAX,
    NICE_MAX,
    NICE_MIN,
    PRIORITY_MAX,
    SPIN_MARGIN_MAX,
    RealtimeConfig,
    RealtimeError,
)


class ParameterError(ValueError):
    """A parameter has the wrong type or an invalid value."""


UNIT = re.compile(r'\[[^\]]+\]')


def _declared_type(value: Any) -> int:
    """A parameter's ROS type (``ParameterType``) from its default."""
    if isinstance(value, (list, tuple)):
        return (ParameterType.PARAMETER_STRING_ARRAY if all(isinstance(v, str) for v in value)
                else ParameterType.PARAMETER_DOUBLE_ARRAY)
    return Parameter.Type.from_parameter_value(value).value


#: Largest value of an unbounded integer range (ROS ranges are int64).
INT_MAX = 2**63 - 1


def ros_range(descriptor: ParameterDescriptor, valid: Range) -> None:
    """Put ``valid`` into ``descriptor``: its closure as a ROS range, the rule in words.

    A ROS range includes its ends, so ``> 0`` shows as ``[0, inf]`` (``[1, INT_MAX]`` for an
    integer); ``additional_constraints`` states the rule exactly.
    """
    descriptor.additional_constraints = valid.requirement()
    if descriptor.type == ParameterType.PARAMETER_INTEGER:
        lo = -INT_MAX - 1 if math.isinf(valid.lo) else math.ceil(valid.lo)
        hi = INT_MAX if math.isinf(valid.hi) else math.floor(valid.hi)
        if valid.lo_open and lo == valid.lo:
            lo += 1
        if valid.hi_open and hi == valid.hi:
            hi -= 1
        descriptor.integer_range = [IntegerRange(from_value=int(lo), to_value=int(hi))]
    elif descriptor.type == ParameterType.PARAMETER_DOUBLE:
        descriptor.floating_point_range = [
            FloatingPointRange(from_value=float(valid.lo), to_value=float(valid.hi))]


def describe(meaning: str, source: str) -> str:
    """One description from the code's meaning and the parameter file's unit and source."""
    unit = UNIT.match(source)
    if meaning and unit and unit.group(0) in meaning:
        source = source[unit.end():].strip()  # the meaning states the unit already
    return '; '.join(text for text in (meaning, source) if text)


class RangedParameters:
    """Node mixin: ``describe_parameter`` shows each parameter's valid range.

    ``declare_tree`` keeps two descriptors per parameter. The node's own (rcl's) holds the
    description and read-only, dynamic typing and no range: rcl would refuse a wrong type
    or an out-of-range value before the node's checks and replace their messages
    (``parameter pid.kp = 'abc': wrong type, expected a float``, ``pid.kp = -1.0: must be
    finite and >= 0``) by its own, which do not name the parameter or its rule. The one
    ``describe_parameter`` returns (``ros2 param describe``, the ``describe_parameters``
    service) has the declared type and the ``FloatingPointRange`` / ``IntegerRange``, which
    the node enforces (``type_refusal``, its validation; ``declare_tree``).
    """

    def describe_parameter(self, name: str) -> ParameterDescriptor:
        """The parameter's descriptor with its valid range (``RangedParameters``)."""
        descriptor = super().describe_parameter(name)  # type: ignore[misc]
        shown: dict[str, ParameterDescriptor] = getattr(self, '_described', {})
        return shown.get(name, descriptor)


def _as_declared(name: str, param: Parameter, declared: int) -> Parameter:
    """``param`` converted to the ``declared`` type: an int (or int list) for a float one.

    Raises:
        ParameterError: for any other mismatch, named as rcl names it.
    """
    if param.type_.value == declared:
        return param
    if declared == ParameterType.PARAMETER_DOUBLE and param.type_ == Parameter.Type.INTEGER:
        return Parameter(name, Parameter.Type.DOUBLE, float(param.value))
    if (declared == ParameterType.PARAMETER_DOUBLE_ARRAY
            and param.type_ == Parameter.Type.INTEGER_ARRAY):
        return Parameter(name, Parameter.Type.DOUBLE_ARRAY, [float(v) for v in param.value])
    value = list(param.value) if hasattr(param.value, '__len__') and not isinstance(
        param.value, str) else param.value
    exc = InvalidParameterTypeException(Parameter(name, value=value),
                                        Parameter.Type(declared).name)
    raise ParameterError(f'parameter {name}: {exc}')


#: How a refusal names a parameter's type (``ParameterType`` value -> words).
TYPE_WORDS = {
    ParameterType.PARAMETER_BOOL: 'a bool (true or false)',
    ParameterType.PARAMETER_INTEGER: 'an integer',
    ParameterType.PARAMETER_DOUBLE: 'a float (an integer is taken as one)',
    ParameterType.PARAMETER_STRING: 'a string',
    ParameterType.PARAMETER_BYTE_ARRAY: 'a byte array',
    ParameterType.PARAMETER_BOOL_ARRAY: 'a list of bools',
    ParameterType.PARAMETER_INTEGER_ARRAY: 'a list of integers',
    ParameterType.PARAMETER_DOUBLE_ARRAY: 'a list of floats (integers are taken as floats)',
    ParameterType.PARAMETER_STRING_ARRAY: 'a list of strings',
}


def _declared(node: Node) -> dict[str, ParameterDescriptor]:
    """The node's descriptors of ``declare_tree``, with the declared type (and range)."""
    shown: dict[str, ParameterDescriptor] = node.__dict__.setdefault('_described', {})
    return shown


def type_refusal(node: Node, params: list[Parameter]) -> str | None:
    """Why a run-time change has the wrong type, naming parameter, type and value; or None.

    The parameters of ``declare_tree`` are dynamically typed for rcl (which would refuse a
    wrong type with ``Wrong parameter type``, naming no parameter): their type is checked
    here, after the integer-for-float conversion of ``_install_int_to_float``.
    """
    declared = _declared(node)
    for param in params:
        descriptor = declared.get(param.name)
        if descriptor is None:
            continue
        expected = TYPE_WORDS.get(descriptor.type, Parameter.Type(descriptor.type).name)
        if param.type_ == Parameter.Type.NOT_SET:
            return f'parameter {param.name}: cannot be deleted; it takes {expected}'
        if param.type_.value != descriptor.type:
            value = param.value
            if hasattr(value, 'tolist'):
                value = value.tolist()
            elif isinstance(value, tuple):
                value = list(value)
            got = TYPE_WORDS.get(param.type_.value, param.type_.name).split(' (')[0]
            return (f'parameter {param.name} = {value!r}: wrong type, expected {expected}, '
                    f'got {got}')
    return None


def _install_int_to_float(node: Node) -> None:
    """Once per node: an int for a float is stored as a float; any other type is refused.

    Run-time ``set_parameters`` of an int (or int list) for a float parameter (or double
    array) stores the float; a value of another type is refused by the node, with the
    parameter, the expected type and the value (``type_refusal``).
    """
    if getattr(node, '_int_to_float', False):
        return

    def convert(params: list[Parameter]) -> list[Parameter]:
        declared = _declared(node)
        out = []
        for param in params:
            if param.name in declared:
                try:
                    param = _as_declared(param.name, param, declared[param.name].type)
                except ParameterError:
                    pass  # refused by check_type, naming it
            out.append(param)
        return out

    def check_type(params: list[Parameter]) -> SetParametersResult:
        reason = type_refusal(node, params)
        if reason is not None:
            node.get_logger().warning(f'parameter change refused: {reason}')
            return SetParametersResult(successful=False, reason=reason)
        return SetParametersResult(successful=True)

    node.add_pre_set_parameters_callback(convert)
    node.add_on_set_parameters_callback(check_type)
    node._int_to_float = True  # type: ignore[attr-defined]


def declare_tree(node: Node, defaults: Mapping[str, Any], descriptions: Mapping[str, str],
                 ranges: Mapping[str, Range] | None = None,
                 read_only: Collection[str] = (),
                 sources: Mapping[str, str] | None = None) -> dict[str, Any]:
    """Declare each ``defaults`` entry and return the values in force.

    A float parameter (or double array) accepts an integer (or a list of integers) as ROS
    users type them (``-p sim.duration:=2``, ``duration:=120`` in a launch) and stores the
    float, at start-up and at run time; any other type is refused, naming the parameter.
    Each descriptor gets its description (the code's meaning, then the parameter file's
    unit and source) and, for the names in ``ranges``, the range: shown by
    ``describe_parameter`` of a ``RangedParameters`` node, enforced by the node's own
    validation (``ranges`` is the range ``validate()`` checks, so both agree).

    Args:
        node: the node.
        defaults: flat ``{name: default}``; lists become double arrays.
        descriptions: the meaning per name (units in brackets where ``sources`` has none).
        ranges: ``{name: Range}`` of numeric parameters, as their validation checks them.
        read_only: names that cannot change after start-up.
        sources: ``{name: comment}`` of the node's parameter file: unit in brackets and
            source (``vdc_experiments.config.parameter_sources``).

    Raises:
        ParameterError: for a value of the wrong type, naming the parameter.
    """
    ranges = ranges or {}
    sources = sources or {}
    shown = _declared(node)
    _install_int_to_float(node)
    values: dict[str, Any] = {}
    for name, default in defaults.items():
        value = default
        if isinstance(default, (list, tuple)):
            strings = all(isinstance(v, str) for v in default)
            value = [str(v) for v in default] if strings else [float(v) for v in default]
        declared = _declared_type(value)
        descriptor = ParameterDescriptor(
            name=name, type=declared, read_only=name in read_only,
            description=describe(descriptions.get(name, ''), sources.get(name, '')))
        try:
            # Dynamically typed for rcl, the type checked by the node (``type_refusal``):
            # rclpy would refuse an int override of a float parameter before the node could
            # convert it, and a string for a float without naming the parameter.
            given = node.declare_parameter(name, value, ParameterDescriptor(
                name=name, dynamic_typing=True))
            param = _as_declared(name, given, declared)
            if param is not given and not node.set_parameters([param])[0].successful:
                raise ParameterError(f'parameter {name}: cannot store {param.value!r}')
            node.set_descriptor(name, ParameterDescriptor(
                name=name, dynamic_typing=True, read_only=descriptor.read_only,
                description=descriptor.description))
        except (InvalidParameterTypeException, ParameterException, TypeError) as exc:
            raise ParameterError(f'parameter {name}: {exc}') from None
        # What describe_parameter shows (RangedParameters): the declared type, the range.
        described = copy.deepcopy(descriptor)
        if name in ranges:
            ros_range(described, ranges[name])
        shown[name] = described
        values[name] = _plain(name, node.get_parameter(name).value)
    return values


def _plain(name: str, got: Any) -> Any:
    """A parameter value as a plain Python value; non-finite floats are refused."""
    if hasattr(got, 'tolist'):
        got = got.tolist()
    elif isinstance(got, tuple):
        got = list(got)
    floats = got if isinstance(got, list) else [got]
    if any(isinstance(v, float) and not math.isfinite(v) for v in floats):
        raise ParameterError(f'parameter {name} = {got}: must be finite')
    return got


def validate_changes(node: Node, values: dict[str, Any],
                     apply: Callable[[dict[str, Any]], None]) -> None:
    """Validate every run-time parameter change before it is accepted.

    Args:
        node: the node whose parameters were declared with ``declare_tree``.
        values: the values in force (``declare_tree``'s result); updated on success.
        apply: called with the full candidate mapping; it raises ``ValueError`` (and changes
            nothing) for an invalid candidate, or puts the candidate into effect.
    """
    _install_int_to_float(node)

    def on_set(params: list[Parameter]) -> SetParametersResult:
        candidate = dict(values)
        reason = type_refusal(node, params)  # this callback may run before check_type's
        if reason is not None:
            node.get_logger().warning(f'parameter change refused: {reason}')
            return SetParametersResult(successful=False, reason=reason)
        try:
            for param in params:
                if param.name in values:
                    candidate[param.name] = _plain(param.name, param.value)
            if candidate != values:
                apply(candidate)
        except ValueError as exc:
            node.get_logger().warning(f'parameter change refused: {exc}')
            return SetParametersResult(successful=False, reason=str(exc))
        changed = sorted(k for k in candidate if candidate[k] != values[k])
        values.update(candidate)
        if changed:
            node.get_logger().info(f'parameters changed: {", ".join(changed)}')
        return SetParametersResult(successful=True)

    node.add_on_set_parameters_callback(on_set)


def parse_required(entries: list[str]) -> dict[str, int]:
    """``['encoder=2', ...]`` -> ``{'encoder': 2}``.

    Raises:
        ParameterError: for an entry that is not ``topic=count`` with count >= 0.
    """
    required: dict[str, int] = {}
    for entry in entries:
        topic, sep, count = str(entry).partition('=')
        if not sep or not topic or not count.strip().isdigit():
            raise ParameterError(
                f'required_subscribers entry {entry!r}: expected topic=count')
        required[topic.strip()] = int(count)
    return required


#: Read-only parameters every node shares, with their values in ``config/common.yaml``.
COMMON_DEFAULTS: dict[str, Any] = {'mode': 'lockstep', 'control_period': 0.001}
COMMON_DESCRIPTIONS = {
    'mode': 'how the graph keeps time [-]',
    'control_period': 'sample and control period T of the graph [s]',
}
MAX_CONTROL_PERIOD = 0.1  # [s] estimate: 10 Hz; slower is no longer a servo loop
CONTROL_PERIOD = Range(0.0, MAX_CONTROL_PERIOD, lo_open=True, unit='s')


def declare_common(node: Node) -> tuple[Mode, float]:
    """Declare ``mode`` and ``control_period`` (read-only) and return them validated.

    Every node calls this instead of declaring the two itself, so both have one name, one
    description and one validation; their values come from ``config/common.yaml``.

    Raises:
        ParameterError: for an unknown mode or a period outside (0, 0.1] s.
    """
    values = declare_tree(node, COMMON_DEFAULTS, COMMON_DESCRIPTIONS,
                          ranges={'control_period': CONTROL_PERIOD},
                          read_only=tuple(COMMON_DEFAULTS),
                          sources=parameter_sources('common.yaml'))
    try:
        mode = Mode.parse(values['mode'])
    except ModeError as exc:
        raise ParameterError(str(exc)) from None
    period = float(values['control_period'])
    CONTROL_PERIOD.check('control_period', period, ParameterError)
    return mode, period


REALTIME_PRIORITY = Range(0, PRIORITY_MAX, unit='-')
REALTIME_NICE = Range(NICE_MIN, NICE_MAX, unit='-')
REALTIME_SPIN_MARGIN = Range(0.0, SPIN_MARGIN_MAX, unit='s')
REALTIME_CPU_LATENCY = Range(-1, CPU_LATENCY_MAX, unit='us')
#: The real-time settings of every node of the graph (plant, bridge, controller, trajectory,
#: recorder): ``realtime.*``.
_REALTIME = RealtimeConfig()  # the defaults' one source
REALTIME_DEFAULTS: dict[str, Any] = {'realtime.priority': _REALTIME.priority,
                                     'realtime.nice': _REALTIME.nice,
                                     'realtime.cpu_affinity': '',
                                     'realtime.lock_memory': _REALTIME.lock_memory,
                                     'realtime.gc_freeze': _REALTIME.freeze_gc,
                                     'realtime.executor': _REALTIME.executor,
                                     'realtime.spin_margin': _REALTIME.spin_margin,
                                     'realtime.cpu_latency': _REALTIME.cpu_latency,
                                     'realtime.intra_process': _REALTIME.intra_process}
REALTIME_DESCRIPTIONS = {
    'realtime.priority': 'SCHED_FIFO priority of every thread, 1..99; 0 = normal scheduler '
                         '(needs CAP_SYS_NICE; refused: one WARN, runs on) [-]',
    'realtime.nice': 'with realtime.priority 0: nice value of every thread, -20..19 (negative '
                     'needs CAP_SYS_NICE; refused: one WARN, runs on) [-]',
    'realtime.cpu_affinity': 'CPUs to run on: 1, [0, 1] or "0,1"; empty = any [-]',
    'realtime.lock_memory': 'mlockall after start-up: no page faults in the loop [-]',
    'realtime.gc_freeze': 'gc.freeze() after start-up [-]',
    'realtime.executor': 'executor: lean (vdc_ros_common.lean_executor), single '
                         '(SingleThreadedExecutor) or events (EventsExecutor) [-]',
    'realtime.spin_margin': 'lean executor: poll this long before each wall-clock timer '
                            'instead of sleeping to it, 0..0.001; 0 = sleep [s]',
    'realtime.cpu_latency': 'hold /dev/cpu_dma_latency at this limit while the node runs: '
                            '0 = idle CPUs poll; -1 = the system setting (needs root; refused: '
                            'one WARN, runs on) [us]',
    'realtime.intra_process': 'lean executor: messages between the nodes of this process '
                              'by direct call while nothing else subscribes; volatile '
                              'topics without subscribers not published [-]',
}


def declare_realtime(node: Node) -> RealtimeConfig:
    """Declare ``realtime.*`` (read-only) and return the validated settings.

    ``run_node`` applies them once the node is built (``vdc_common.realtime.apply``).

    Raises:
        ParameterError: for an invalid setting, naming it.
    """
    fixed = {k: v for k, v in REALTIME_DEFAULTS.items() if k != 'realtime.cpu_affinity'}
    values = declare_tree(node, fixed, REALTIME_DESCRIPTIONS,
                          ranges={'realtime.priority': REALTIME_PRIORITY,
                                  'realtime.nice': REALTIME_NICE,
                                  'realtime.spin_margin': REALTIME_SPIN_MARGIN,
                                  'realtime.cpu_latency': REALTIME_CPU_LATENCY},
                          read_only=tuple(fixed))
    # CPUs as ROS users type them: 1 (an integer), [0, 1] or "0,1".
    name = 'realtime.cpu_affinity'
    value = node.declare_parameter(name, '', ParameterDescriptor(
        name=name, dynamic_typing=True, read_only=True,
        description=REALTIME_DESCRIPTIONS[name])).value
    try:
        if isinstance(value, int) and not isinstance(value, bool):
            cpus: tuple[int, ...] = (value,)
        elif isinstance(value, str):
            cpus = tuple(int(c) for c in value.split(',')) if value.strip() else ()
        else:
            cpus = tuple(int(c) for c in value)
    except (TypeError, ValueError):
        raise ParameterError(f'{name} = {value!r}: must be a CPU number, a list of them or '
                             '"0,1"') from None
    try:
        return RealtimeConfig(priority=int(values['realtime.priority']),
                              nice=int(values['realtime.nice']), cpus=cpus,
                              lock_memory=bool(values['realtime.lock_memory']),
                              freeze_gc=bool(values['realtime.gc_freeze']),
                              executor=str(values['realtime.executor']),
                              spin_margin=float(values['realtime.spin_margin']),
                              cpu_latency=int(values['realtime.cpu_latency']),
                              intra_process=bool(values['realtime.intra_process'])).validate()
    except RealtimeError as exc:
        raise ParameterError(str(exc)) from None
