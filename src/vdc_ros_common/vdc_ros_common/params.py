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

import math
from collections.abc import Callable, Collection, Mapping
from typing import Any

from rcl_interfaces.msg import (
    FloatingPointRange,
    ParameterDescriptor,
    ParameterType,
    SetParametersResult,
)
from rclpy.exceptions import InvalidParameterTypeException, ParameterException
from rclpy.node import Node
from rclpy.parameter import Parameter

from vdc_common.modes import Mode, ModeError


class ParameterError(ValueError):
    """A parameter has the wrong type or an invalid value."""


def _descriptor(name: str, value: Any, description: str,
                ranges: Mapping[str, tuple[float, float]], read_only: bool
                ) -> ParameterDescriptor:
    descriptor = ParameterDescriptor(name=name, description=description, read_only=read_only)
    if name in ranges and isinstance(value, float) and not isinstance(value, bool):
        lo, hi = ranges[name]
        descriptor.floating_point_range = [FloatingPointRange(from_value=lo, to_value=hi)]
    if isinstance(value, (list, tuple)):
        strings = all(isinstance(v, str) for v in value)
        descriptor.type = (ParameterType.PARAMETER_STRING_ARRAY if strings
                           else ParameterType.PARAMETER_DOUBLE_ARRAY)
    return descriptor


def declare_tree(node: Node, defaults: Mapping[str, Any], descriptions: Mapping[str, str],
                 ranges: Mapping[str, tuple[float, float]] | None = None,
                 read_only: Collection[str] = ()) -> dict[str, Any]:
    """Declare each ``defaults`` entry and return the values in force.

    Args:
        node: the node.
        defaults: flat ``{name: default}``; lists become double arrays.
        descriptions: text per name (units in brackets); missing names get ''.
        ranges: optional ``{name: (lo, hi)}`` for float parameters.
        read_only: names that cannot change after start-up.

    Raises:
        ParameterError: for a value of the wrong type, naming the parameter.
    """
    ranges = ranges or {}
    values: dict[str, Any] = {}
    for name, default in defaults.items():
        value = default
        if isinstance(default, (list, tuple)):
            strings = all(isinstance(v, str) for v in default)
            value = [str(v) for v in default] if strings else [float(v) for v in default]
        descriptor = _descriptor(name, value, descriptions.get(name, ''), ranges,
                                 name in read_only)
        try:
            param = node.declare_parameter(name, value, descriptor)
        except (InvalidParameterTypeException, ParameterException, TypeError) as exc:
            raise ParameterError(f'parameter {name}: {exc}') from None
        values[name] = _plain(name, param.value)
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
    def on_set(params: list[Parameter]) -> SetParametersResult:
        candidate = dict(values)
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
    'mode': 'lockstep (simulated time, /clock) | realtime (wall clock) [-]',
    'control_period': 'sample and control period T of the graph [s]',
}
MAX_CONTROL_PERIOD = 0.1  # [s] estimate: 10 Hz; slower is no longer a servo loop


def declare_common(node: Node) -> tuple[Mode, float]:
    """Declare ``mode`` and ``control_period`` (read-only) and return them validated.

    Every node calls this instead of declaring the two itself, so both have one name, one
    description and one validation; their values come from ``config/common.yaml``.

    Raises:
        ParameterError: for an unknown mode or a period outside (0, 0.1] s.
    """
    values = declare_tree(node, COMMON_DEFAULTS, COMMON_DESCRIPTIONS,
                          read_only=tuple(COMMON_DEFAULTS))
    try:
        mode = Mode.parse(values['mode'])
    except ModeError as exc:
        raise ParameterError(str(exc)) from None
    period = float(values['control_period'])
    if not 0.0 < period <= MAX_CONTROL_PERIOD:
        raise ParameterError(f'control_period = {period}: must lie in (0, '
                             f'{MAX_CONTROL_PERIOD:g}] s')
    return mode, period
