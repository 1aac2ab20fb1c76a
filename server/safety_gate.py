"""The last step before the actuators: only finite torques within the motors' ratings pass."""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray


def gate_torques(tau: NDArray[np.float64], limit: float) -> tuple[NDArray[np.float64], bool]:
    """Clip torques [N·m] to ±limit; a non-finite command becomes 0 and is reported (True)."""
    finite = np.isfinite(tau)
    bad = not bool(finite.all())
    if bad:
        tau = np.where(finite, tau, 0.0)
    return np.clip(tau, -limit, limit), bad
