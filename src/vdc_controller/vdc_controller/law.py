"""The control-law contract: what every law offers the node, the offline loop and the tools.

A law is a pure object (no ROS, no clock). It is built once for a fixed control period T
(``LawSpec.create(config, period)``) and then called once per period:

* ``update(reference, sample)``: one period of the law; returns a ``LawOutput``.
* ``held()``: the output of a period in which the law does not run (a fail-safe 0 V),
  without changing any state.
* ``resume()``: restart signal windows (differentiators, filters) after a gap; learnt
  state (integrals, adaptive estimates) is kept, so the command does not jump.
* ``reset()``: back to the initial state.
* ``retune(config)``: new gains from the next period, keeping the learnt state.

Every output has the common part (``u``, ``u_d``, ``error``, ``omega``, ``saturated``) and
the law's own terms (``terms()``: name -> value, in the order and units of the law's
``term_specs()``). The controller node publishes the common part in named fields of
``ControllerStatus`` and the terms as its ``term_names``/``term_units``/``term_values``
arrays, so that a new law needs no message change.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import Protocol, TypeVar

from vdc_controller.types import Reference, Sample

ConfigT = TypeVar('ConfigT')
ConfigT_contra = TypeVar('ConfigT_contra', contravariant=True)


@dataclass(frozen=True)
class TermSpec:
    """One of a law's own terms, as published in ``ControllerStatus``.

    Attributes:
        name: snake_case name, unique within the law (e.g. ``required_torque``).
        unit: SI unit (e.g. ``N m``; ``-`` for a dimensionless value or a flag as 0/1).
        description: what it is, with the thesis equation number.
    """

    name: str
    unit: str
    description: str


class LawOutput(Protocol):
    """The common part of one period's output, plus the law's own terms.

    Attributes:
        u: command sent to the valve [V].
        u_d: command before the backlash inverse [V] (``u`` for a law without one).
        error: theta_d - theta [rad].
        omega: the law's shaft velocity estimate [rad/s].
        saturated: the command was clamped at the valve limit.
    """

    @property
    def u(self) -> float: ...  # noqa: D102

    @property
    def u_d(self) -> float: ...  # noqa: D102

    @property
    def error(self) -> float: ...  # noqa: D102

    @property
    def omega(self) -> float: ...  # noqa: D102

    @property
    def saturated(self) -> bool: ...  # noqa: D102

    def terms(self) -> Mapping[str, float]:
        """The law's own terms: ``{name: value}`` in ``term_specs()`` order (NaN if unset)."""
        ...


class ControlLaw(Protocol[ConfigT_contra]):
    """A control law with a fixed period (module docstring).

    Attributes:
        period: the control period T [s], fixed at construction.
    """

    @property
    def period(self) -> float: ...  # noqa: D102

    @property
    def variant(self) -> str:
        """A short note on the law's structure (e.g. ``motion backlash inverse``), or ''."""
        ...

    def term_specs(self) -> tuple[TermSpec, ...]:
        """Name, unit and meaning of each entry of ``LawOutput.terms()``."""
        ...

    def update(self, reference: Reference, sample: Sample) -> LawOutput:
        """One control period: the command for ``sample`` tracking ``reference``."""
        ...

    def held(self) -> LawOutput:
        """The output of a period without a law update: 0 V, no state change."""
        ...

    def resume(self) -> None:
        """Restart the signal windows after a gap, keeping the learnt state."""
        ...

    def reset(self) -> None:
        """Return to the initial state."""
        ...

    def retune(self, config: ConfigT_contra) -> None:
        """Use a new configuration from the next period, keeping the learnt state."""
        ...
