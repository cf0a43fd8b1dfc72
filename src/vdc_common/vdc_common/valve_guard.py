"""The valve's fail-safes: what voltage may reach the valve (no ROS; time passed in).

One guard serves the three places a valve command ends: the hardware bridge, the
simulator node (real time) and the target emulator (the I/O board's own dead-man).
``ValveGuard.output(now)`` is the only way to a voltage for the valve. It is 0 V unless
all of these hold:

* the output is enabled (the lifecycle node is active);
* no fault is latched. A supply pressure above ``supply_pressure_max`` or a shaft angle
  outside ``[angle_min, angle_max]`` latches a fault (``Latch`` bits) that stays until
  ``clear()`` is called while the condition is gone;
* the last valid command is at most ``command_timeout`` old (the dead-man).

A command that is NaN, infinite or beyond +-``voltage_limit`` is rejected and counted, so
a bad value never reaches the valve. What happens to the output then is the guard's
``OnReject`` rule, one per user:

* ``FORGET`` (the bridge): the last valid command is forgotten, so the output drops to 0 V
  at once and no older value is replayed in its place; the dead-man engages.
* ``ZERO`` (the simulator node): 0 V takes the held command's place at once, while the
  dead-man keeps timing the last valid command (it does not engage for a rejection).
* ``KEEP`` (the emulated I/O board): the rejected datagram is ignored; the last valid
  command stays in force until the dead-man timeout.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from enum import Enum, IntFlag
from typing import ClassVar

from vdc_common.ranges import POSITIVE, Range, check_fields


class SafetyError(ValueError):
    """A safety limit is invalid; the message names it and its range."""


class Latch(IntFlag):
    """Latched faults; the values are those of ``BridgeStatus.FAULT_*``."""

    NONE = 0
    SUPPLY_OVERPRESSURE = 1
    ANGLE_LIMIT = 2


class OnReject(Enum):
    """What a rejected command does to the output (module docstring)."""

    FORGET = 'forget'
    ZERO = 'zero'
    KEEP = 'keep'


@dataclass(frozen=True)
class SafetyLimits:
    """Numbers of the fail-safes.

    Attributes:
        command_timeout: dead-man: oldest valid command still applied [s].
        voltage_limit: largest |command| accepted [V].
        supply_pressure_max: supply pressure that latches a fault [Pa].
        angle_min, angle_max: soft limits of the shaft angle [rad].
    """

    command_timeout: float = 0.02
    voltage_limit: float = 10.0
    supply_pressure_max: float = 2.2e7
    angle_min: float = -0.52359878
    angle_max: float = 1.04719755
    #: Valid range of each field with one of its own (``validate`` and the nodes'
    #: descriptors); the angle limits need only min < max.
    RANGES: ClassVar[dict[str, Range]] = {
        'command_timeout': Range(0.0, 1.0, lo_open=True, unit='s'),
        'voltage_limit': Range(0.0, 10.0, lo_open=True, unit='V',
                               note='the 4WRPEH input range'),
        'supply_pressure_max': POSITIVE}

    def validate(self) -> SafetyLimits:
        """Raise SafetyError naming the first invalid limit and its range."""
        check_fields(self, self.RANGES, 'safety.', SafetyError)
        if not (math.isfinite(self.angle_min) and math.isfinite(self.angle_max)
                and self.angle_min < self.angle_max):
            raise SafetyError(f'safety.angle_min = {self.angle_min!r}, safety.angle_max = '
                              f'{self.angle_max!r}: need finite angle_min < angle_max')
        return self


class ValveGuard:
    """The valve output's state machine (rules in the module docstring).

    Args:
        limits: the fail-safe numbers (validated here).
        on_reject: what a rejected command does to the output.

    Attributes:
        enabled: the output may be non-zero (the bridge's lifecycle; True elsewhere).
        latched: the latched faults.
        rejected: commands rejected so far.
        deadman_events: times the dead-man engaged while enabled.
        deadman: the dead-man held the output at 0 V at the last ``output()`` (True before
            the first).
    """

    def __init__(self, limits: SafetyLimits, on_reject: OnReject = OnReject.FORGET) -> None:
        self.limits = limits.validate()
        self.on_reject = on_reject
        self.enabled = False
        self.latched = Latch.NONE
        self.rejected = 0
        self.deadman_events = 0
        self.deadman = True
        self._voltage = 0.0
        self._since: float | None = None

    def valid(self, voltage: float) -> bool:
        """True for a finite command within +-``voltage_limit``."""
        return math.isfinite(voltage) and abs(voltage) <= self.limits.voltage_limit

    def on_command(self, voltage: float, now: float) -> bool:
        """A command arrived at ``now`` [s]; False (counted, ``on_reject`` applied) if invalid."""
        if not self.valid(voltage):
            self.rejected += 1
            if self.on_reject is OnReject.FORGET:
                self._since = None
            elif self.on_reject is OnReject.ZERO:
                self._voltage = 0.0
            return False
        self._voltage = voltage
        self._since = now
        return True

    def conditions(self, angle: float, supply: float) -> Latch:
        """The fault conditions a sample [rad, Pa] shows (latched or not)."""
        found = Latch.NONE
        if not supply <= self.limits.supply_pressure_max:
            found |= Latch.SUPPLY_OVERPRESSURE
        if not self.limits.angle_min <= angle <= self.limits.angle_max:
            found |= Latch.ANGLE_LIMIT
        return found

    def on_sample(self, angle: float, supply: float) -> Latch:
        """Check a sample [rad, Pa]; the faults it latched now (NONE if none)."""
        new = self.conditions(angle, supply) & ~self.latched
        self.latched |= new
        return new

    def clear(self, angle: float, supply: float) -> tuple[bool, str]:
        """Clear the latched faults if their conditions are gone (the last sample's values)."""
        if not self.latched:
            return True, 'no fault latched'
        still = self.conditions(angle, supply)
        if still:
            return False, f'not cleared: {still.name} still present'
        cleared = self.latched
        self.latched = Latch.NONE
        self._since = None  # a fresh command is needed before the valve moves again
        return True, f'cleared {cleared.name}'

    def stale(self, now: float) -> bool:
        """True when no valid command is at most ``command_timeout`` old at ``now``."""
        return self._since is None or now - self._since > self.limits.command_timeout

    def output(self, now: float) -> float:
        """The voltage allowed to reach the valve at ``now`` [V]."""
        stale = self.stale(now)
        if stale and not self.deadman and self.enabled:
            self.deadman_events += 1
        self.deadman = stale
        if not self.enabled or self.latched or stale:
            return 0.0
        return self._voltage

    def command_age(self, now: float) -> float:
        """Age of the last valid command [s] (inf if none)."""
        return math.inf if self._since is None else now - self._since
