"""First-order lag (low-pass) filter with exact zero-order-hold discretisation."""

from __future__ import annotations

import math


def _check_time(name: str, value: float, *, allow_zero: bool) -> float:
    """Return ``value`` as float if it is a finite time [s] (> 0, or >= 0 with ``allow_zero``)."""
    value = float(value)
    if not math.isfinite(value):
        raise ValueError(f"{name} must be finite, got {value}")
    if value < 0.0 or (value == 0.0 and not allow_zero):
        bound = ">= 0" if allow_zero else "> 0"
        raise ValueError(f"{name} must be {bound}, got {value}")
    return value


class FirstOrderLag:
    """Discrete first-order lag ``τ·ẏ + y = u``.

    Update per step: ``y ← y + a·(u − y)`` with ``a = 1 − exp(−dt/τ)`` (exact for an input held
    constant over the step). ``τ = 0`` passes the input straight through (``a = 1``).

    Args:
        tau_s: time constant τ [s], >= 0.
        dt_s: step length dt [s], > 0.
        initial: initial output y [any unit].
    """

    __slots__ = ("_a", "_y")

    def __init__(self, tau_s: float, dt_s: float, initial: float = 0.0) -> None:
        tau = _check_time("tau_s", tau_s, allow_zero=True)
        dt = _check_time("dt_s", dt_s, allow_zero=False)
        self._a = 1.0 if tau == 0.0 else -math.expm1(-dt / tau)
        self._y = float(initial)

    @property
    def value(self) -> float:
        """The current output y [unit of the input]."""
        return self._y

    def reset(self, value: float = 0.0) -> None:
        """Set the output y to ``value`` [unit of the input]."""
        self._y = float(value)

    def step(self, u: float) -> float:
        """Advance one step: ``y ← y + a·(u − y)``; returns the new y [unit of the input]."""
        y = self._y + self._a * (u - self._y)
        self._y = y
        return y
