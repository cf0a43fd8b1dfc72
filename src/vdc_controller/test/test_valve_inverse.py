"""(3.61) inverts (3.51) where (3.65)-(3.66) hold."""

import math

import pytest
from hypothesis import assume, given
from hypothesis import strategies as st

from vdc_controller import valve_inverse as vi
from vdc_controller.errors import ControllerError

MODEL = vi.ValveModel()
LENGTHS = MODEL.chamber_lengths(0.2)
pressures = st.floats(0.0, 2.0e7)


@given(u_fd=st.floats(-0.05, 0.05), p_a=pressures, p_b=pressures,
       p_s=st.floats(5e6, 2.1e7))
def test_inverse_is_exact_where_conditions_hold(u_fd, p_a, p_b, p_s):
    g_pos, g_neg = vi.branch_gains(p_a, p_b, p_s, LENGTHS, MODEL)
    assume(g_pos > MODEL.min_gain and g_neg > MODEL.min_gain)
    s, feasible = vi.invert(u_fd, p_a, p_b, p_s, LENGTHS, MODEL)
    assert feasible
    assert vi.flow_function(s, p_a, p_b, p_s, LENGTHS, MODEL) == pytest.approx(
        u_fd, rel=1e-12, abs=1e-18)
    assert math.copysign(1.0, s) == math.copysign(1.0, u_fd) or s == 0.0


def test_flow_function_is_branch_gain_times_voltage():
    p_a, p_b, p_s = 6e6, 4e6, 1e7
    g_pos, g_neg = vi.branch_gains(p_a, p_b, p_s, LENGTHS, MODEL)
    assert vi.flow_function(2.0, p_a, p_b, p_s, LENGTHS, MODEL) == pytest.approx(2.0 * g_pos)
    assert vi.flow_function(-2.0, p_a, p_b, p_s, LENGTHS, MODEL) == pytest.approx(-2.0 * g_neg)
    # Y_v theta_v: (3.53)-(3.54).
    y = vi.valve_regressor(2.0, p_a, p_b, p_s, LENGTHS, MODEL)
    assert y[1] == 0.0 and y[2] == 0.0
    assert y[0] == pytest.approx(vi.signed_sqrt(p_s - p_a, 2e5) / LENGTHS[0] * 2.0)


def test_infeasible_branch_is_flagged_and_bounded():
    # p_A at supply and p_B at tank: no positive flow function can be produced.
    s, feasible = vi.invert(1e-3, 1e7, 0.0, 1e7, LENGTHS, MODEL)
    assert not feasible
    assert s == pytest.approx(1e-3 / MODEL.min_gain)


def test_signed_sqrt_without_laminar_region_is_the_thesis_function():
    assert vi.signed_sqrt(4.0, 0.0) == 2.0
    assert vi.signed_sqrt(-9.0, 0.0) == -3.0
    assert vi.signed_sqrt(0.0, 0.0) == 0.0


def test_validation_names_the_field():
    with pytest.raises(ControllerError, match='c_p1'):
        vi.ValveModel(c_p1=-1.0).validate()
