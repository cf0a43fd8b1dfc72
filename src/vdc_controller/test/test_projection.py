"""Projection function P (2.24) and its discrete step."""

import pytest
from hypothesis import given
from hypothesis import strategies as st

from vdc_controller.errors import ControllerError
from vdc_controller.projection import check_bounds, projected_step, projection_rate


@pytest.mark.parametrize('value, s, expected', [
    (0.0, 1.0, 2.0),     # inside: rho s
    (0.0, -1.0, -2.0),
    (-1.0, -1.0, 0.0),   # at lower bound, pushed down: kappa = 0
    (-1.0, 1.0, 2.0),    # at lower bound, pushed up: moves
    (1.0, 1.0, 0.0),     # at upper bound, pushed up: kappa = 0
    (1.0, -1.0, -2.0),   # at upper bound, pushed down: moves
    (-1.5, 0.0, 0.0),    # below and s = 0
])
def test_rate_follows_2_24(value, s, expected):
    assert projection_rate(value, s, 2.0, -1.0, 1.0) == expected


@given(value=st.floats(-1, 1), s=st.floats(-1e6, 1e6), rho=st.floats(0, 1e6),
       dt=st.floats(1e-6, 1.0))
def test_step_never_leaves_the_bounds(value, s, rho, dt):
    new = projected_step(value, s, rho, -1.0, 1.0, dt)
    assert -1.0 <= new <= 1.0


def test_interior_step_is_forward_euler():
    assert projected_step(0.1, 2.0, 3.0, -1.0, 1.0, 0.01) == pytest.approx(0.16)


def test_check_bounds_names_the_estimate():
    with pytest.raises(ControllerError, match='theta_x.*outside'):
        check_bounds('theta_x', 2.0, 0.0, 1.0)
    with pytest.raises(ControllerError, match='exceeds'):
        check_bounds('theta_x', 0.5, 1.0, 0.0)
