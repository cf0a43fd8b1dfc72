"""The plant contract: what a closed loop needs from a simulated (or emulated) arm.

A plant is sampled with a fixed period T set at construction: ``step(u)`` holds the valve
command ``u`` [V] for one period, ``measure()`` samples the sensors as the rig's I/O board
would, and ``true_state()`` gives the physical state by name for logs and checks (what no
sensor on a rig delivers). ``HydraulicPlant`` (the 1-DOF E3.150-360 arm) implements it; a
second variant, for example a 2-DOF arm, implements the same three calls.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Protocol, runtime_checkable

from hydraulic_plant_sim.sensors import Measurement


@runtime_checkable
class Plant(Protocol):
    """A sampled plant (module docstring).

    ``isinstance(obj, Plant)`` checks that the members exist, not their signatures; mypy
    checks those.

    Attributes:
        period: the sample period T [s].
    """

    @property
    def period(self) -> float: ...  # noqa: D102

    def step(self, u: float) -> None:
        """Hold valve command ``u`` [V] for one period and integrate."""
        ...

    def measure(self) -> Measurement:
        """Sample the sensors (encoder, pressure transmitters)."""
        ...

    def true_state(self) -> Mapping[str, float]:
        """The physical state by name, SI units; at least ``theta`` [rad], ``omega`` [rad/s]."""
        ...
