"""Limits of the reference: angle, velocity and acceleration, checked and enforced.

Two layers, so that a reference outside the rig's envelope never goes out unreported:

* ``check_profile`` samples a profile over its horizon at start-up (and before a run-time
  parameter change is accepted) and raises ``ProfileError`` naming the first limit it
  exceeds, the peak and when it occurs. A profile that breaks a limit is refused.
* ``ReferenceLimiter`` clips every published sample into the limits and returns which were
  active (``Limited`` bits), which the node puts in the message and counts. It catches what
  the start-up scan cannot see: an unbounded run past the scanned horizon.

The clip is per quantity: theta in [angle_min, angle_max], |omega| <= velocity_max,
|alpha| <= acceleration_max [rad, rad/s, rad/s^2].
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from enum import IntFlag
from typing import ClassVar

from trajectory_gen.profiles import Profile, ProfileError
from vdc_common.ranges import POSITIVE, Range, check_fields


class Limited(IntFlag):
    """Which limit clipped a sample; the values are those of ``Reference.LIMITED_*``."""

    NONE = 0
    ANGLE = 1
    VELOCITY = 2
    ACCELERATION = 4


@dataclass(frozen=True)
class ReferenceLimits:
    """Envelope of the reference.

    Attributes:
        angle_min, angle_max: soft limits of theta_d [rad].
        velocity_max: bound on |theta_d_dot| [rad/s].
        acceleration_max: bound on |theta_d_ddot| [rad/s^2].
    """

    angle_min: float = -0.52359878
    angle_max: float = 1.04719755
    velocity_max: float = 1.0
    acceleration_max: float = 10.0
    #: Valid range of each field with one of its own (``validate`` and the node's
    #: descriptors); the angle limits need only min < max.
    RANGES: ClassVar[dict[str, Range]] = dict.fromkeys(('velocity_max', 'acceleration_max'),
                                                       POSITIVE)

    def validate(self) -> ReferenceLimits:
        """Raise ProfileError naming an invalid limit and its allowed range."""
        if not (math.isfinite(self.angle_min) and math.isfinite(self.angle_max)
                and self.angle_min < self.angle_max):
            raise ProfileError(f'limits.angle_min = {self.angle_min!r}, limits.angle_max = '
                               f'{self.angle_max!r}: need finite angle_min < angle_max')
        check_fields(self, self.RANGES, 'limits.', ProfileError)
        return self


def check_profile(profile: Profile, limits: ReferenceLimits, horizon: float, dt: float
                  ) -> None:
    """Sample ``profile`` at t = k dt over [0, horizon] and refuse it if it leaves the limits.

    Raises:
        ProfileError: naming the limit, the peak value and the time it is reached.
    """
    if not (horizon > 0.0 and dt > 0.0):
        raise ProfileError(f'check horizon {horizon!r} and step {dt!r} must be > 0')
    worst: dict[str, tuple[float, float]] = {}
    for k in range(int(horizon / dt) + 1):
        t = k * dt
        theta, omega, alpha = profile(t)
        for name, value in (('angle', theta), ('velocity', abs(omega)),
                            ('acceleration', abs(alpha))):
            if name == 'angle':
                bad = not limits.angle_min <= theta <= limits.angle_max
                size = abs(theta - min(max(theta, limits.angle_min), limits.angle_max))
            else:
                bad = not value <= getattr(limits, f'{name}_max')
                size = value
            if bad and (name not in worst or size > worst[name][0]):
                worst[name] = (size, t)
    for name, unit in (('angle', 'rad'), ('velocity', 'rad/s'), ('acceleration', 'rad/s^2')):
        if name not in worst:
            continue
        _, t = worst[name]
        theta, omega, alpha = profile(t)
        value = {'angle': theta, 'velocity': omega, 'acceleration': alpha}[name]
        allowed = (f'[{limits.angle_min:g}, {limits.angle_max:g}]' if name == 'angle' else
                   f'[-{getattr(limits, name + "_max"):g}, {getattr(limits, name + "_max"):g}]')
        raise ProfileError(f'reference {name} reaches {value:.6g} {unit} at t = {t:g} s, '
                           f'outside limits.{name} range {allowed} {unit}')


class ReferenceLimiter:
    """Clips samples into ``ReferenceLimits`` and counts the clipped ones."""

    def __init__(self, limits: ReferenceLimits) -> None:
        self.limits = limits.validate()
        self.clipped = 0

    def apply(self, theta: float, omega: float, alpha: float
              ) -> tuple[float, float, float, Limited]:
        """Return the clipped (theta [rad], omega [rad/s], alpha [rad/s^2]) and the bits."""
        lim = self.limits
        flags = Limited.NONE
        if not lim.angle_min <= theta <= lim.angle_max:
            theta = min(max(theta, lim.angle_min), lim.angle_max)
            flags |= Limited.ANGLE
        if not abs(omega) <= lim.velocity_max:
            omega = math.copysign(lim.velocity_max, omega)
            flags |= Limited.VELOCITY
        if not abs(alpha) <= lim.acceleration_max:
            alpha = math.copysign(lim.acceleration_max, alpha)
            flags |= Limited.ACCELERATION
        if flags:
            self.clipped += 1
        return theta, omega, alpha, flags
