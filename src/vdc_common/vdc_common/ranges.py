"""Valid ranges of numeric settings: one statement used by ``validate()`` and by the nodes.

A frozen configuration dataclass lists the range of each numeric field in a ``RANGES``
class variable; its ``validate()`` checks the fields through ``Range.check``, and the node
that declares the field as a ROS parameter puts the same range in the parameter's
descriptor (``vdc_ros_common.params``), so ``ros2 param describe`` shows what the validation
enforces. A ROS range is closed, so an open end (``> 0``) is shown as its closure and stated
in words (``Range.requirement``).
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass


@dataclass(frozen=True)
class Range:
    """An interval of valid values, ends included unless marked open.

    Attributes:
        lo, hi: the ends (infinite for none).
        lo_open, hi_open: the end itself is not valid.
        unit: shown after a bounded interval in the message, e.g. ``s``.
        note: shown in parentheses at the end of the message.
        finite_word: the message says "finite" (False where finiteness is checked, and
            reported, separately).
    """

    lo: float = -math.inf
    hi: float = math.inf
    lo_open: bool = False
    hi_open: bool = False
    unit: str = ''
    note: str = ''
    finite_word: bool = True

    def contains(self, value: float) -> bool:
        """``value`` is finite and inside."""
        if not math.isfinite(value):
            return False
        above = value > self.lo if self.lo_open else value >= self.lo
        below = value < self.hi if self.hi_open else value <= self.hi
        return above and below

    def requirement(self) -> str:
        """The rule in words, e.g. ``must be finite and > 0`` or ``must lie in (0, 1] s``."""
        finite = 'finite and ' if self.finite_word else ''
        if math.isinf(self.hi) and not math.isinf(self.lo):
            text = f'must be {finite}{">" if self.lo_open else ">="} {_text(self.lo)}'
        elif math.isinf(self.lo) and not math.isinf(self.hi):
            text = f'must be {finite}{"<" if self.hi_open else "<="} {_text(self.hi)}'
        else:
            text = (f'must lie in {"(" if self.lo_open else "["}{_text(self.lo)}, '
                    f'{_text(self.hi)}'
                    f'{")" if self.hi_open else "]"}')
            if self.unit:
                text += f' {self.unit}'
        return f'{text} ({self.note})' if self.note else text

    def check(self, name: str, value: float, error: type[ValueError]) -> None:
        """Raise ``error('<name> = <value>: <requirement>')`` unless ``value`` is inside."""
        if not self.contains(value):
            raise error(f'{name} = {value!r}: {self.requirement()}')


def _text(value: float) -> str:
    """An end as written: integers in full, floats short (``0``, ``0.1``, ``1e+07``)."""
    return str(value) if isinstance(value, int) else f'{value:g}'


#: ``> 0`` and ``>= 0``, the two most common ranges.
POSITIVE = Range(0.0, lo_open=True)
NON_NEGATIVE = Range(0.0)


def check_fields(obj: object, ranges: Mapping[str, Range], prefix: str,
                 error: type[ValueError]) -> None:
    """``Range.check`` every field of ``obj`` named in ``ranges``, in order.

    Args:
        obj: the dataclass instance.
        ranges: ``{field: Range}``.
        prefix: put before the field name in the message, e.g. ``'pid.'``.
        error: the exception class to raise.
    """
    for name, valid in ranges.items():
        valid.check(f'{prefix}{name}', getattr(obj, name), error)
