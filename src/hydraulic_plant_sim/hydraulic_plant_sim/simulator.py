"""The plant as a sampled system: hold a valve command for one period, then measure.

``HydraulicPlant.step(u, dt)`` is the lock-step primitive both the offline experiment and
the ROS simulator node use. It never reads a clock: time advances by the ``dt`` passed in.
"""

from __future__ import annotations

import math

import numpy as np

from hydraulic_plant_sim import model
from hydraulic_plant_sim.params import PlantError, PlantParams
from hydraulic_plant_sim.sensors import Measurement, SensorModel


class HydraulicPlant:
    """Simulated rig: state, integrator and sensors.

    Args:
        params: validated plant parameters.
        theta0: initial shaft angle [rad]; the plant starts at rest in static equilibrium.
    """

    def __init__(self, params: PlantParams, theta0: float = 0.0) -> None:
        self.params = params.validate()
        self._p = model.pack_params(params)
        self._sensors = SensorModel(params)
        self.x = model.static_equilibrium(theta0, params)
        self.t = 0.0
        self.last_command = 0.0

    @property
    def packed(self) -> np.ndarray:
        """The packed parameter vector of ``model`` (read-only use)."""
        return self._p

    def step(self, u: float, dt: float) -> None:
        """Hold valve command ``u`` [V] for ``dt`` [s] and integrate.

        Raises:
            PlantError: if ``u`` or ``dt`` is not finite, or ``dt`` <= 0.
        """
        if not math.isfinite(u):
            raise PlantError(f'valve command {u!r} is not finite')
        if not (math.isfinite(dt) and dt > 0.0):
            raise PlantError(f'time step {dt!r} must be finite and > 0')
        substeps = model.substeps_for(dt, self.params.max_substep)
        model.rk4_integrate(self.x, float(u), self._p, float(dt), substeps)
        self.t += dt
        self.last_command = float(u)

    def measure(self) -> Measurement:
        """Sample the encoder and the three pressure transmitters."""
        x = self.x
        return self._sensors.measure(
            float(x[model.S_TH]), float(x[model.S_PA]), float(x[model.S_PB]),
            self.params.supply_pressure)

    @property
    def theta(self) -> float:
        """True shaft angle [rad]."""
        return float(self.x[model.S_TH])

    @property
    def omega(self) -> float:
        """True shaft angular velocity [rad/s]."""
        return float(self.x[model.S_W])
