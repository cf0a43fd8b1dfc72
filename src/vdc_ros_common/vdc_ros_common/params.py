"""Parameter declaration with descriptors, and validation with a clear, named error.

``declare_tree`` declares every entry of a (flat, dotted) defaults mapping with a
descriptor, reads the values given by ``--params-file`` or ``-p``, and returns them as a
flat dict. A wrong type is reported as ``ParameterError`` naming the parameter. The
package's own ``validate()`` checks the values; ``run_node`` turns any ``ValueError`` into
a logged fatal error and exit code 2, so a bad value stops the node with a message that
names the parameter.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any

from rcl_interfaces.msg import FloatingPointRange, ParameterDescriptor, ParameterType
from rclpy.exceptions import InvalidParameterTypeException, ParameterException
from rclpy.node import Node


class ParameterError(ValueError):
    """A parameter has the wrong type or an invalid value."""


def _descriptor(name: str, value: Any, description: str,
                ranges: Mapping[str, tuple[float, float]]) -> ParameterDescriptor:
    descriptor = ParameterDescriptor(name=name, description=description)
    if name in ranges and isinstance(value, float) and not isinstance(value, bool):
        lo, hi = ranges[name]
        descriptor.floating_point_range = [FloatingPointRange(from_value=lo, to_value=hi)]
    if isinstance(value, (list, tuple)):
        strings = all(isinstance(v, str) for v in value)
        descriptor.type = (ParameterType.PARAMETER_STRING_ARRAY if strings
                           else ParameterType.PARAMETER_DOUBLE_ARRAY)
    return descriptor


def declare_tree(node: Node, defaults: Mapping[str, Any], descriptions: Mapping[str, str],
                 ranges: Mapping[str, tuple[float, float]] | None = None) -> dict[str, Any]:
    """Declare each ``defaults`` entry and return the values in force.

    Args:
        node: the node.
        defaults: flat ``{name: default}``; lists become double arrays.
        descriptions: text per name (units in brackets); missing names get ''.
        ranges: optional ``{name: (lo, hi)}`` for float parameters.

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
        descriptor = _descriptor(name, value, descriptions.get(name, ''), ranges)
        try:
            param = node.declare_parameter(name, value, descriptor)
        except (InvalidParameterTypeException, ParameterException, TypeError) as exc:
            raise ParameterError(f'parameter {name}: {exc}') from None
        got = param.value
        if hasattr(got, 'tolist'):
            got = got.tolist()
        elif isinstance(got, tuple):
            got = list(got)
        if isinstance(got, float) and not math.isfinite(got):
            raise ParameterError(f'parameter {name} = {got}: must be finite')
        values[name] = got
    return values
