"""Input supervision of a control law: rejected inputs, range flags, stale data, resume.

Nothing here reads a clock: the caller passes the time ``now`` [s] on its own clock (the
node's ROS clock, so simulated time in lock-step). The rules:

* **Rejection.** A sample, pressure or reference with a NaN or infinite value is counted and
  never reaches the law (``accept``). A period whose inputs were rejected commands 0 V.
* **Range flags.** An angle outside ``[angle_min, angle_max]`` or a pressure outside
  ``[pressure_min, pressure_max]`` is flagged (``range_faults``); the law still runs, as
  a plausible reading outside the soft limits is information the operator must see, not a
  reason to drop the valve.
* **Staleness.** Once a channel (encoder, pressures) has delivered data, it is stale when its
  last valid message is older than ``stale_timeout``; then the valve gets 0 V. The node
  checks every ``check_period``, so the reaction time is at most
  ``stale_timeout + check_period`` (plus the scheduling delay of the node).
* **Resume.** The law runs again as soon as every channel is fresh. If it has not run for
  more than ``RESUME_GAP`` control periods, the caller first calls the controller's
  ``resume()``, which restarts the derivative and filter windows from the new sample (the
  Harrison-Stoten window (4.1) spans 6 periods: a longer gap would read as a velocity
  spike) and keeps the integral and the adaptive estimates. They were frozen while the law
  did not run, so there is nothing to wind up and no jump.
"""

from __future__ import annotations

import math
from collections.abc import Iterable
from dataclasses import dataclass
from enum import IntFlag
from typing import ClassVar

from vdc_common.ranges import Range, check_fields
from vdc_controller.errors import ControllerError
from vdc_controller.types import Sample, all_finite

#: Control periods without a law update after which the controller's filters restart.
RESUME_GAP = 6
CHANNELS = ('encoder', 'pressures', 'reference')
WATCHED = ('encoder', 'pressures')


class Fault(IntFlag):
    """Fault bits; the values are those of ``ControllerStatus.FAULT_*``."""

    NONE = 0
    STALE_ENCODER = 1
    STALE_PRESSURES = 2
    NONFINITE_INPUT = 4
    ANGLE_RANGE = 8
    PRESSURE_RANGE = 16


STALE_BITS = {'encoder': Fault.STALE_ENCODER, 'pressures': Fault.STALE_PRESSURES}


@dataclass(frozen=True)
class SupervisorConfig:
    """Timeouts and soft limits of the inputs.

    Attributes:
        stale_timeout: age after which a channel's data is stale [s].
        check_period: how often the node checks the age [s].
        angle_min, angle_max: soft limits of the shaft angle [rad].
        pressure_min, pressure_max: plausible range of a gauge pressure [Pa].
    """

    stale_timeout: float = 0.02
    check_period: float = 0.002
    angle_min: float = -0.52359878
    angle_max: float = 1.04719755
    pressure_min: float = -1.0e5
    pressure_max: float = 2.5e7
    #: Valid range of each field with one of its own (``validate`` and the node's
    #: descriptors); the limits need only min < max.
    RANGES: ClassVar[dict[str, Range]] = dict.fromkeys(
        ('stale_timeout', 'check_period'), Range(0.0, 1.0, lo_open=True, unit='s'))

    def validate(self) -> SupervisorConfig:
        """Raise ControllerError naming the first invalid value and its range."""
        check_fields(self, self.RANGES, 'supervisor.', ControllerError)
        if not self.check_period <= self.stale_timeout:
            raise ControllerError(
                f'supervisor.check_period = {self.check_period!r}: must not exceed '
                f'supervisor.stale_timeout = {self.stale_timeout!r}')
        for lo, hi in (('angle_min', 'angle_max'), ('pressure_min', 'pressure_max')):
            a, b = getattr(self, lo), getattr(self, hi)
            if not (math.isfinite(a) and math.isfinite(b) and a < b):
                raise ControllerError(f'supervisor.{lo} = {a!r}, supervisor.{hi} = {b!r}: '
                                      f'need finite {lo} < {hi}')
        return self


class InputSupervisor:
    """Tracks the inputs of one controller (rules in the module docstring)."""

    def __init__(self, config: SupervisorConfig, period: float) -> None:
        """Args: config: the limits; period: the nominal control period T [s]."""
        self.config = config.validate()
        if not period > 0.0:
            raise ControllerError(f'control_period = {period!r}: must be > 0')
        self.period = period
        self.rejected = dict.fromkeys(CHANNELS, 0)
        self.stale_events = 0
        self._last: dict[str, float | None] = dict.fromkeys(CHANNELS, None)
        self._last_run: float | None = None
        self._stale = Fault.NONE

    @property
    def rejected_total(self) -> int:
        """Rejected messages over all channels."""
        return sum(self.rejected.values())

    def accept(self, channel: str, values: Iterable[float], now: float) -> bool:
        """Admit one message of ``channel``; False (and counted) if a value is not finite."""
        if not all_finite(values):
            self.rejected[channel] += 1
            return False
        self._last[channel] = now
        return True

    def range_faults(self, sample: Sample) -> Fault:
        """ANGLE_RANGE / PRESSURE_RANGE bits of a sample."""
        c = self.config
        flags = Fault.NONE
        if not c.angle_min <= sample.theta <= c.angle_max:
            flags |= Fault.ANGLE_RANGE
        if not all(c.pressure_min <= p <= c.pressure_max
                   for p in (sample.p_a, sample.p_b, sample.p_s)):
            flags |= Fault.PRESSURE_RANGE
        return flags

    def stale_faults(self, now: float) -> Fault:
        """STALE_* bits at ``now``; a channel that never delivered is waiting, not stale.

        A transition into the stale state counts one ``stale_events``.
        """
        flags = Fault.NONE
        for channel in WATCHED:
            last = self._last[channel]
            if last is not None and now - last > self.config.stale_timeout:
                flags |= STALE_BITS[channel]
        if flags and not self._stale:
            self.stale_events += 1
        self._stale = flags
        return flags

    @property
    def stale(self) -> Fault:
        """The STALE_* bits of the last ``stale_faults`` check."""
        return self._stale

    @property
    def watching(self) -> bool:
        """A watched channel has delivered and was fresh at the last check.

        Only such a channel can turn stale; while none is (nothing came yet, or all went
        stale), a check finds nothing new until a message comes.
        """
        return any(self._last[c] is not None and not self._stale & STALE_BITS[c]
                   for c in WATCHED)

    def release(self, now: float) -> bool:
        """The law runs at ``now``; True if the controller must ``resume()`` first."""
        last, self._last_run = self._last_run, now
        return last is not None and now - last > RESUME_GAP * self.period * (1.0 + 1e-9)
