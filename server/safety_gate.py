"""The last step before the actuators: only finite torques within the motors' ratings pass."""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray


def gate_torques(
    tau: NDArray[np.float64], limit: NDArray[np.float64]
) -> tuple[NDArray[np.float64], bool]:
    """Clip torques [N·m] to ±limit (per motor); a non-finite command becomes 0 (reported True)."""
    bad = not math.isfinite(float(tau.sum()))
    if bad:
        tau = np.where(np.isfinite(tau), tau, 0.0)
    return np.clip(tau, -limit, limit, out=tau), bad
