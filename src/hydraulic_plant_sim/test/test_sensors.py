"""Encoder and pressure transmitter models (thesis 4.1)."""

import math

import pytest

from hydraulic_plant_sim import HydraulicPlant, PlantError, PlantParams, SensorModel

QUIET = {'angle_noise_std': 0.0, 'pressure_noise_std': 0.0}


def test_encoder_counts_floor_of_angle(params):
    sensors = SensorModel(params.replace(**QUIET))
    q = 2 * math.pi / 4096
    assert sensors.encoder_counts(0.0) == 0
    assert sensors.encoder_counts(0.999 * q) == 0
    assert sensors.encoder_counts(1.001 * q) == 1
    assert sensors.encoder_counts(-0.5 * q) == -1
    m = sensors.measure(10.0 * q + 1e-9, 0.0, 0.0, 0.0)
    assert m.theta == pytest.approx(10.0 * q)


def test_pressure_range_and_resolution(params):
    sensors = SensorModel(params.replace(**QUIET))
    assert sensors.pressure(-3e5) == 0.0
    assert sensors.pressure(300e5) == 250e5
    assert sensors.pressure(50.1e5) == pytest.approx(50.0e5)
    assert sensors.pressure(50.13e5) == pytest.approx(50.25e5)


def test_noise_is_reproducible_with_the_seed():
    p = PlantParams(angle_noise_std=1e-3, pressure_noise_std=1e4, noise_seed=5)
    a = [SensorModel(p).measure(0.2, 5e6, 4e6, 1e7) for _ in range(1)]
    b = [SensorModel(p).measure(0.2, 5e6, 4e6, 1e7) for _ in range(1)]
    assert a == b
    noisy = SensorModel(p)
    readings = {noisy.measure(0.2, 5e6, 4e6, 1e7).p_a for _ in range(20)}
    assert len(readings) > 1


def test_plant_step_rejects_bad_inputs(params):
    plant = HydraulicPlant(params, theta0=0.2)
    with pytest.raises(PlantError, match='not finite'):
        plant.step(math.nan)
    with pytest.raises(PlantError, match='time step'):
        plant.advance(0.0, 0.0)
    plant.step(0.0)
    assert plant.t == pytest.approx(1e-3)
