"""Signal processing of thesis 4.1: Harrison-Stoten derivative (4.1) and GMA filter (4.2)."""

from __future__ import annotations

from collections import deque

from vdc_controller.errors import ControllerError

# (4.1) weighs x(k), x(k-1), ..., x(k-5) by 5, 3, 1, -1, -3, -5. The thesis prints the last
# term as x(5T); it is x(kT - 5T). The weights are twice the deviations of the sample times
# from their mean, so (4.1) is the least-squares slope over six samples: exact on any ramp.
HS_DENOMINATOR = 35.0


class HarrisonStotenDerivative:
    """x_dot(kT) = (5x_k + 3x_(k-1) + x_(k-2) - x_(k-3) - 3x_(k-4) - 5x_(k-5)) / (35 T).

    Until six samples are in, the missing ones repeat the first sample, so the estimate
    starts at zero instead of with a spike. The estimate is the slope at the window centre,
    2.5 T in the past.
    """

    def __init__(self) -> None:
        self._window: deque[float] = deque(maxlen=6)

    def reset(self) -> None:
        """Forget all samples."""
        self._window.clear()

    def update(self, x: float, dt: float) -> float:
        """Add sample ``x`` and return the derivative estimate [unit of x per s].

        Raises:
            ControllerError: if ``dt`` is not > 0.
        """
        if not dt > 0.0:
            raise ControllerError(f'sample time dt = {dt!r} must be > 0')
        window = self._window
        if not window:
            window.extend([x] * 6)
        window.appendleft(x)
        w = window
        total = (5.0 * w[0] + 3.0 * w[1] + w[2] - w[3] - 3.0 * w[4] - 5.0 * w[5])
        return total / (HS_DENOMINATOR * dt)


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
