"""How a node graph runs: in lock-step simulated time or on the wall clock."""

from __future__ import annotations

from enum import StrEnum


class ModeError(ValueError):
    """A mode name that is not one of ``Mode``."""


class Mode(StrEnum):
    """The run mode every node of a graph shares (``config/common.yaml``: ``mode``).

    Attributes:
        LOCKSTEP: simulated time; the plant (or bridge) publishes /clock and waits for the
            command of each tick, so results do not depend on CPU load.
        REALTIME: the wall clock; samples flow at 1/period Hz and the controller reacts to
            each encoder sample.
    """

    LOCKSTEP = 'lockstep'
    REALTIME = 'realtime'

    @classmethod
    def parse(cls, value: object, name: str = 'mode') -> Mode:
        """The ``Mode`` named ``value``.

        Raises:
            ModeError: naming the parameter and the valid choices.
        """
        try:
            return cls(str(value))
        except ValueError:
            choices = ' | '.join(m.value for m in cls)
            raise ModeError(f'{name} = {value!r}: must be {choices}') from None
