"""Shared fixtures of the plant tests."""

import pytest

from hydraulic_plant_sim import PlantParams


@pytest.fixture
def params() -> PlantParams:
    return PlantParams().validate()
