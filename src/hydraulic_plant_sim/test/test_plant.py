"""The plant contract: HydraulicPlant is a Plant."""

import math

from hydraulic_plant_sim import HydraulicPlant, Measurement, Plant, PlantParams
from vdc_common.units import DEG


def sampled(plant: Plant, u: float, periods: int) -> list[Measurement]:
    """Drive any Plant through the contract alone (what closed_loop does)."""
    samples = []
    for _ in range(periods):
        samples.append(plant.measure())
        plant.step(u)
    return samples


def test_hydraulic_plant_satisfies_the_protocol(params):
    plant = HydraulicPlant(params, theta0=12.0 * DEG, period=2e-3)
    assert isinstance(plant, Plant)
    assert plant.period == 2e-3
    samples = sampled(plant, 0.5, 20)
    assert all(isinstance(s, Measurement) for s in samples)
    state = plant.true_state()
    assert {'theta', 'omega'} <= set(state)
    assert all(isinstance(v, float) and math.isfinite(v) for v in state.values())
    assert state['omega'] > 0.0  # a positive command turns the shaft positively


def test_something_else_is_not_a_plant():
    assert not isinstance(PlantParams(), Plant)
    assert not isinstance(object(), Plant)
