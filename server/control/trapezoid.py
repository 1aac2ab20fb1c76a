"""Synchronised trapezoidal velocity profile in joint space.

Every joint follows q(t) = q0 + (q1 − q0)·s(t) with one common normalised profile s: [0, T] →
[0, 1]: constant acceleration A for the accel time T_a, cruise at V = A·T_a, constant
deceleration for the last T_a (a triangle when T_a = T/2). From s(T) = 1: V·(T − T_a) = 1.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

FloatArray = NDArray[np.float64]


def _frozen_copy(value: ArrayLike) -> FloatArray:
    """A read-only float copy of ``value``."""
    arr = np.array(value, dtype=np.float64)
    arr.flags.writeable = False
    return arr


@dataclass(frozen=True, eq=False)
class JointTrapezoid:
    """A planned joint move.

    Attributes:
        q0: start joint positions, shape (n,) [rad].
        q1: end joint positions, shape (n,) [rad].
        duration_s: total duration T [s].
        accel_time_s: duration T_a of each of the accelerating and decelerating phases [s],
            0 <= T_a <= T/2 (0 for a move of zero length).
    """

    q0: FloatArray
    q1: FloatArray
    duration_s: float
    accel_time_s: float

    def __post_init__(self) -> None:
        """Store read-only copies of the endpoints and check the timing."""
        q0 = _frozen_copy(self.q0)
        q1 = _frozen_copy(self.q1)
        if q0.shape != q1.shape or q0.ndim != 1:
            raise ValueError(f"q0 and q1 must be 1-D of equal shape, got {q0.shape}, {q1.shape}")
        if not (
            math.isfinite(self.duration_s)
            and 0.0 <= self.accel_time_s <= 0.5 * self.duration_s
            and (self.accel_time_s > 0.0 or not np.any(q1 != q0))
        ):
            raise ValueError(
                f"need 0 < accel_time_s <= duration_s / 2 (0 only for zero motion), got "
                f"duration_s={self.duration_s}, accel_time_s={self.accel_time_s}"
            )
        object.__setattr__(self, "q0", q0)
        object.__setattr__(self, "q1", q1)

    @property
    def peak_rate(self) -> float:
        """Cruise rate of the normalised profile V = 1 / (T − T_a) [1/s] (0 for zero motion)."""
        if self.accel_time_s == 0.0:
            return 0.0
        return 1.0 / (self.duration_s - self.accel_time_s)

    def sample(self, t: float) -> tuple[FloatArray, FloatArray, FloatArray]:
        """Joint positions [rad], velocities [rad/s] and accelerations [rad/s²] at time t [s].

        t is clamped to [0, T]: before the start this is (q0, 0, 0), after the end (q1, 0, 0).
        s(t) = A·t²/2 (t < T_a), A·T_a²/2 + V·(t − T_a) (cruise), 1 − A·(T − t)²/2 (t > T − T_a).
        """
        T = self.duration_s
        Ta = self.accel_time_s
        zeros = np.zeros_like(self.q0)
        if t <= 0.0 or Ta == 0.0:
            return self.q0.copy(), zeros, zeros.copy()
        if t >= T:
            return self.q1.copy(), zeros, zeros.copy()
        V = 1.0 / (T - Ta)
        A = V / Ta
        if t < Ta:
            s, sd, sdd = 0.5 * A * t * t, A * t, A
        elif t <= T - Ta:
            s, sd, sdd = 0.5 * A * Ta * Ta + V * (t - Ta), V, 0.0
        else:
            tr = T - t
            s, sd, sdd = 1.0 - 0.5 * A * tr * tr, A * tr, -A
        delta = self.q1 - self.q0
        return self.q0 + delta * s, delta * sd, delta * sdd


def _limit(name: str, value: ArrayLike, n: int) -> FloatArray:
    """``value`` broadcast to shape (n,), finite and > 0, or ValueError."""
    arr = np.asarray(value, dtype=np.float64)
    if arr.ndim > 1 or (arr.ndim == 1 and arr.shape[0] != n):
        raise ValueError(f"{name} must be a scalar or have shape ({n},), got {arr.shape}")
    arr = np.broadcast_to(arr, (n,))
    if not np.all(np.isfinite(arr) & (arr > 0.0)):
        raise ValueError(f"{name} must be finite and > 0, got {arr}")
    return arr


def plan_synchronized_trapezoid(
    q0: ArrayLike,
    q1: ArrayLike,
    v_max: ArrayLike,
    a_max: ArrayLike,
    min_duration_s: float = 0.0,
) -> JointTrapezoid:
    """Plan the shortest synchronised trapezoid from q0 to q1 [rad] within the joint limits.

    With Δ_i = q1_i − q0_i, the normalised limits are V_lim = min_i v_max_i / |Δ_i| [1/s] and
    A_lim = min_i a_max_i / |Δ_i| [1/s²]. Trapezoid when V_lim² / A_lim < 1: T_a = V_lim / A_lim,
    T = 1 / V_lim + T_a; otherwise triangle: T_a = sqrt(1 / A_lim), T = 2·T_a.
    If T < min_duration_s, the profile is stretched in time by k = min_duration_s / T (T and T_a
    scale by k, so velocities scale by 1/k and accelerations by 1/k², keeping the shape).

    Args:
        q0: start positions, shape (n,) [rad].
        q1: end positions, shape (n,) [rad].
        v_max: velocity limits [rad/s], scalar or shape (n,), > 0.
        a_max: acceleration limits [rad/s²], scalar or shape (n,), > 0.
        min_duration_s: lower bound on the duration [s], >= 0.
    """
    start = np.asarray(q0, dtype=np.float64)
    end = np.asarray(q1, dtype=np.float64)
    if start.ndim != 1 or start.shape != end.shape:
        raise ValueError(f"q0 and q1 must be 1-D of equal shape, got {start.shape}, {end.shape}")
    if not (np.all(np.isfinite(start)) and np.all(np.isfinite(end))):
        raise ValueError("q0 and q1 must be finite")
    if not (math.isfinite(min_duration_s) and min_duration_s >= 0.0):
        raise ValueError(f"min_duration_s must be finite and >= 0, got {min_duration_s}")
    n = start.shape[0]
    v_lim = _limit("v_max", v_max, n)
    a_lim = _limit("a_max", a_max, n)
    distance = np.abs(end - start)
    moving = distance > 0.0
    if not np.any(moving):
        return JointTrapezoid(start, end, float(min_duration_s), 0.0)
    V = float(np.min(v_lim[moving] / distance[moving]))
    A = float(np.min(a_lim[moving] / distance[moving]))
    if V * V < A:
        accel_time = V / A
        duration = 1.0 / V + accel_time
    else:
        accel_time = math.sqrt(1.0 / A)
        duration = 2.0 * accel_time
    if duration < min_duration_s:
        accel_time = (accel_time / duration) * min_duration_s
        duration = float(min_duration_s)
    return JointTrapezoid(start, end, duration, accel_time)
