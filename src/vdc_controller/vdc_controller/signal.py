"""Signal processing of thesis 4.1: Harrison-Stoten derivative (4.1) and GMA filter (4.2)."""

from __future__ import annotations

import operator
from collections import deque

from vdc_controller.errors import ControllerError

# (4.1) weighs x(k), x(k-1), ..., x(k-5) by 5, 3, 1, -1, -3, -5. The thesis prints the last
# term as x(5T); it is x(kT - 5T). The weights are twice the deviations of the sample times
# from their mean, so (4.1) is the least-squares slope over six samples: exact on any ramp.
HS_DENOMINATOR = 35.0
#: The window of (4.1) [samples].
HS_WINDOW = 6


class HarrisonStotenDerivative:
    """Least-squares slope over the last N samples; N = 6 is (4.1).

    x_dot(kT) = sum_i (N - 1 - 2 i) x(k - i) / (T N (N^2 - 1) / 6),  i = 0 .. N - 1

    For N = 6 the weights are 5, 3, 1, -1, -3, -5 and the denominator 35 T, as (4.1). The
    estimate is the slope at the window centre, (N - 1) T / 2 in the past. A longer window
    trades delay for noise: white noise of std s on x gives a slope of std
    s sqrt(12 / (N (N^2 - 1))) / T, so N = 20 has 0.11 times the noise of N = 6 and
    9.5 ms instead of 2.5 ms of delay at T = 1 ms.

    Until N samples are in, the missing ones repeat the first sample, so the estimate starts
    at zero instead of with a spike.
    """

    def __init__(self, window: int = HS_WINDOW) -> None:
        if isinstance(window, bool) or not isinstance(window, int) or window < 2:
            raise ControllerError(f'derivative window = {window!r}: must be an integer >= 2')
        self.window = window
        self._weights = tuple(float(window - 1 - 2 * i) for i in range(window))
        self._denominator = window * (window * window - 1) / 6.0
        self._samples: deque[float] = deque(maxlen=window)

    def reset(self) -> None:
        """Forget all samples."""
        self._samples.clear()

    def update(self, x: float, dt: float) -> float:
        """Add sample ``x`` and return the derivative estimate [unit of x per s].

        Raises:
            ControllerError: if ``dt`` is not > 0.
        """
        if not dt > 0.0:
            raise ControllerError(f'sample time dt = {dt!r} must be > 0')
        samples = self._samples
        if not samples:
            samples.extend([x] * self.window)
        samples.appendleft(x)
        total: float = sum(map(operator.mul, self._weights, samples))
        return total / (self._denominator * dt)


class GmaFilter:
    """Geometric moving average (4.2): y(k) = (1 - sigma) y(k-1) + sigma u(k).

    The first sample initialises the output, so there is no start-up transient.
    """

    def __init__(self, sigma: float = 0.6) -> None:
        if not 0.0 < sigma <= 1.0:
            raise ControllerError(f'gma_sigma = {sigma!r}: must lie in (0, 1]')
        self.sigma = sigma
        self._y: float | None = None

    def reset(self) -> None:
        """Forget the state."""
        self._y = None

    def update(self, u: float) -> float:
        """Filter one sample."""
        y = self._y
        y = u if y is None else (1.0 - self.sigma) * y + self.sigma * u
        self._y = y
        return y
