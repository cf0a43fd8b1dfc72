"""A toy control law as a plug-in: a proportional law on the angle, u = k_P e.

Importing this module registers the law ``toy_p`` (``vdc_controller.registry``); that is all
a new law needs: this one module and its ``register`` line. The controller node loads it
with ``-p plugins:="['toy_law']"`` when this directory is on PYTHONPATH; the tests
``test_registry.py`` and ``vdc_bringup/test/test_toy_law_graph.py`` use it.

It reuses the PID's ``pid.kp`` and ``pid.u_max`` parameters, so it needs no parameter of
its own (a law with its own section would add it to ``presets``).
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

from vdc_controller import presets, registry
from vdc_controller.errors import ControllerError
from vdc_controller.law import TermSpec
from vdc_controller.types import Reference, Sample, inputs_finite

NAME = 'toy_p'
TERMS = (TermSpec('p_term', 'V', 'k_P e, the P part of (4.3)'),
         TermSpec('velocity_difference', 'rad/s', 'backward difference of the angle'))


@dataclass(frozen=True)
class ToyConfig:
    """Gain and clamp of the toy law.

    Attributes:
        kp: k_P [V/rad] (``pid.kp``).
        u_max: output clamp [V] (``pid.u_max``).
    """

    kp: float
    u_max: float


def configure(flat: Mapping[str, Any]) -> ToyConfig:
    """``pid.kp`` and ``pid.u_max`` of the flat parameters (validated as the PID's)."""
    gains = presets.pid_gains(flat)
    return ToyConfig(gains.kp, gains.u_max)


@dataclass(frozen=True)
class ToyOutput:
    """One period of the toy law (the common part and two terms)."""

    u: float
    error: float
    omega: float
    saturated: bool
    p_term: float

    @property
    def u_d(self) -> float:
        """No backlash inverse: ``u`` [V]."""
        return self.u

    def terms(self) -> dict[str, float]:
        """``{name: value}`` in ``TERMS`` order."""
        return {'p_term': self.p_term, 'velocity_difference': self.omega}


class ToyP:
    """u = clamp(k_P (theta_d - theta)); a ``ControlLaw[ToyConfig]``."""

    def __init__(self, config: ToyConfig, period: float) -> None:
        if not period > 0.0:
            raise ControllerError(f'control period = {period!r}: must be > 0')
        self.config = config
        self._period = period
        self._last: float | None = None

    @property
    def period(self) -> float:
        """The control period T [s]."""
        return self._period

    @property
    def variant(self) -> str:
        """No variant."""
        return ''

    def term_specs(self) -> tuple[TermSpec, ...]:
        """``TERMS``."""
        return TERMS

    def update(self, reference: Reference, sample: Sample) -> ToyOutput:
        """One period: the P command, or ``held()`` for a non-finite input."""
        if not inputs_finite(reference, sample):
            return self.held()
        omega = 0.0 if self._last is None else (sample.theta - self._last) / self._period
        self._last = sample.theta
        error = reference.theta - sample.theta
        p_term = self.config.kp * error
        u = max(-self.config.u_max, min(self.config.u_max, p_term))
        return ToyOutput(u, error, omega, abs(p_term) > self.config.u_max, p_term)

    def held(self) -> ToyOutput:
        """0 V, terms NaN, no state change."""
        nan = math.nan
        return ToyOutput(0.0, nan, nan, False, nan)

    def resume(self) -> None:
        """Forget the last angle (the difference would span the gap)."""
        self._last = None

    def reset(self) -> None:
        """Back to the initial state."""
        self._last = None

    def retune(self, config: ToyConfig) -> None:
        """New gain from the next period."""
        self.config = config


registry.register(registry.LawSpec(NAME, 'toy P law (test plug-in)', configure, ToyP))
