"""Simulated helical-spline hydraulic rotary actuator with backlash (no ROS imports)."""

from hydraulic_plant_sim.params import PlantError, PlantParams
from hydraulic_plant_sim.plant import Plant
from hydraulic_plant_sim.sensors import Measurement, SensorModel
from hydraulic_plant_sim.simulator import HydraulicPlant

__all__ = ['HydraulicPlant', 'Measurement', 'Plant', 'PlantError', 'PlantParams', 'SensorModel']
