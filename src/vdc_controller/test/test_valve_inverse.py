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


def test_infeasible_branch_is_flagged_and_closes_the_valve():
    # p_A at supply and p_B at tank: no positive flow function can be produced.
    s, feasible = vi.invert(1e-3, 1e7, 0.0, 1e7, LENGTHS, MODEL)
    assert not feasible
    assert s == 0.0
    # p_A above supply (intensification): g+ < 0, a positive valve would empty A into P.
    g_pos, _ = vi.branch_gains(1.08e7, 1e5, 1e7, LENGTHS, MODEL)
    assert g_pos < 0.0
    assert vi.invert(1e-3, 1.08e7, 1e5, 1e7, LENGTHS, MODEL) == (0.0, False)


@given(u_fd=st.floats(-0.05, 0.05), p_a=st.floats(0.0, 2.5e7), p_b=st.floats(0.0, 2.5e7),
       p_s=st.floats(5e6, 2.1e7))
def test_the_command_is_bounded_and_of_the_demands_sign_at_any_pressure(u_fd, p_a, p_b, p_s):
    s, feasible = vi.invert(u_fd, p_a, p_b, p_s, LENGTHS, MODEL)
    assert abs(s) <= abs(u_fd) / MODEL.min_gain * (1.0 + 1e-12)
    assert s == 0.0 or math.copysign(1.0, s) == math.copysign(1.0, u_fd)
    # Where it moves the valve, the flow function it produces has the demand's sign.
    u_f = vi.flow_function(s, p_a, p_b, p_s, LENGTHS, MODEL)
    assert u_f * u_fd >= 0.0


def test_the_damped_inverse_is_continuous_at_the_gain_floor():
    # Sweep p_A toward and past p_s with p_B at tank: g+ falls through g_min to below 0.
    u_fd, p_s = 2e-3, 1e7
    previous = None
    for p_a in [p_s * (0.90 + 0.0001 * i) for i in range(2000)]:
        s, _ = vi.invert(u_fd, p_a, 0.0, p_s, LENGTHS, MODEL)
        if previous is not None:
            assert abs(s - previous) < 0.05  # V per 1 kPa step: no jump to the limit
        previous = s
    assert previous == 0.0


def test_signed_sqrt_without_laminar_region_is_the_thesis_function():
    assert vi.signed_sqrt(4.0, 0.0) == 2.0
    assert vi.signed_sqrt(-9.0, 0.0) == -3.0
    assert vi.signed_sqrt(0.0, 0.0) == 0.0


def test_validation_names_the_field():
    with pytest.raises(ControllerError, match='c_p1'):
        vi.ValveModel(c_p1=-1.0).validate()


def test_chamber_lengths_include_the_dead_volumes():
    phi = 0.7
    r = MODEL.transmission_ratio
    length_a, length_b = MODEL.chamber_lengths(phi)
    assert length_a == pytest.approx(MODEL.dead_volume_a / MODEL.area_a + r * phi, rel=1e-12)
    assert length_b == pytest.approx(MODEL.dead_volume_b / MODEL.area_b
                                     + r * (2.0 * math.pi - phi), rel=1e-12)


def test_regressor_and_gains_are_3_53_to_3_57_with_a_tank_pressure():
    # A 2 bar return line: every V(p - p_r) of (3.53) shows p_r.
    model = vi.ValveModel(tank_pressure=2e5, c_p1=3e-8, c_n1=4e-8, c_p2=5e-8, c_n2=6e-8)
    p_a, p_b, p_s = 6e6, 4e6, 1e7
    la, lb = LENGTHS
    v = vi.signed_sqrt
    dpl = model.laminar_pressure
    assert vi.valve_regressor(2.0, p_a, p_b, p_s, LENGTHS, model) == pytest.approx(
        (v(p_s - p_a, dpl) / la * 2.0, 0.0, 0.0, v(p_b - 2e5, dpl) / lb * 2.0), rel=1e-12)
    assert vi.valve_regressor(-2.0, p_a, p_b, p_s, LENGTHS, model) == pytest.approx(
        (0.0, v(p_a - 2e5, dpl) / la * -2.0, v(p_s - p_b, dpl) / lb * -2.0, 0.0), rel=1e-12)
    g_pos, g_neg = vi.branch_gains(p_a, p_b, p_s, LENGTHS, model)
    assert g_pos == pytest.approx(3e-8 * v(p_s - p_a, dpl) / la + 6e-8 * v(p_b - 2e5, dpl) / lb,
                                  rel=1e-12)  # (3.56)
    assert g_neg == pytest.approx(4e-8 * v(p_a - 2e5, dpl) / la + 5e-8 * v(p_s - p_b, dpl) / lb,
                                  rel=1e-12)  # (3.57)


def test_chamber_lengths_never_fall_below_a_tenth_of_the_dead_length():
    # Past the end stops (a wrong calibration, a sensor fault) the lengths stay positive.
    length_a, _ = MODEL.chamber_lengths(-2.0)
    _, length_b = MODEL.chamber_lengths(2.0 * math.pi + 2.0)
    assert length_a == pytest.approx(0.1 * MODEL.dead_volume_a / MODEL.area_a, rel=1e-12)
    assert length_b == pytest.approx(0.1 * MODEL.dead_volume_b / MODEL.area_b, rel=1e-12)
