"""Harrison-Stoten derivative (4.1) and GMA filter (4.2)."""

import pytest
from hypothesis import given
from hypothesis import strategies as st

from vdc_controller.errors import ControllerError
from vdc_controller.signal import HS_DENOMINATOR, GmaFilter, HarrisonStotenDerivative


def impulse_weights() -> list[float]:
    """The weight the filter gives x(k - i), read from its response to a unit impulse."""
    weights = []
    for i in range(6):
        hs = HarrisonStotenDerivative()
        hs.update(0.0, 1.0)  # fills the window with zeros
        for k in range(6):
            estimate = hs.update(1.0 if k == 5 - i else 0.0, 1.0)
        weights.append(estimate * HS_DENOMINATOR)
    return weights


def test_weights_are_a_least_squares_slope():
    weights = impulse_weights()
    assert weights == [5.0, 3.0, 1.0, -1.0, -3.0, -5.0]  # (4.1)
    assert sum(weights) == 0.0
    # Sample i is taken at -i T: sum(w_i * (-i)) must equal the denominator.
    assert sum(w * -i for i, w in enumerate(weights)) == HS_DENOMINATOR


@given(slope=st.floats(-1e3, 1e3), offset=st.floats(-1e3, 1e3),
       dt=st.sampled_from([1e-4, 1e-3, 1e-2]))
def test_exact_on_a_ramp(slope, offset, dt):
    hs = HarrisonStotenDerivative()
    estimate = 0.0
    for k in range(10):
        estimate = hs.update(offset + slope * k * dt, dt)
    assert estimate == pytest.approx(slope, rel=1e-9, abs=1e-6)


def test_starts_at_zero_and_rejects_bad_dt():
    hs = HarrisonStotenDerivative()
    assert hs.update(3.0, 1e-3) == 0.0
    with pytest.raises(ControllerError, match='dt'):
        hs.update(3.0, 0.0)


def test_gma_step_response_is_geometric():
    gma = GmaFilter(0.6)
    assert gma.update(0.0) == 0.0
    for k in range(1, 8):
        assert gma.update(1.0) == pytest.approx(1.0 - 0.4**k)


def test_gma_sigma_range():
    with pytest.raises(ControllerError, match='gma_sigma'):
        GmaFilter(0.0)
    with pytest.raises(ControllerError, match='gma_sigma'):
        GmaFilter(1.5)
