"""The lock-step start gate: begin only once the graph has been ready for a while (no ROS).

Discovery is not atomic: a subscriber counted once may not yet be matched by every
publisher. The node that starts a run (the plant, the bridge) therefore starts tick 0
only after its readiness condition has held without a break for ``hold`` seconds. Time is
passed in (a monotonic clock in the nodes).
"""

from __future__ import annotations

import math


class StartGate:
    """Opens when ``ready`` has been true for ``hold`` seconds in a row; then stays open.

    Args:
        hold: how long the condition must hold [s] (0.5 s in the nodes).
    """

    def __init__(self, hold: float = 0.5) -> None:
        if not (math.isfinite(hold) and hold >= 0.0):
            raise ValueError(f'start gate hold = {hold!r}: must be finite and >= 0')
        self.hold = hold
        self.opened = False
        self._since: float | None = None

    def update(self, ready: bool, now: float) -> bool:
        """Feed the condition at ``now`` [s]; True once the gate is open."""
        if self.opened:
            return True
        if not ready:
            self._since = None
            return False
        if self._since is None:
            self._since = now
        self.opened = now - self._since >= self.hold
        return self.opened
