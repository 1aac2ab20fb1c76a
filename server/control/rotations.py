"""Quaternion order conversions, elementary rotations and the vector check they use (numpy).

Ours and MuJoCo's quaternions are w-x-y-z (docs/conventions.md); Pinocchio/Eigen's are x-y-z-w.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike, NDArray

FloatArray = NDArray[np.float64]


def _vec(value: ArrayLike, n: int, what: str) -> FloatArray:
    arr = np.asarray(value, dtype=np.float64).reshape(-1)
    if arr.shape != (n,):
        raise ValueError(f"{what} needs {n} values, got shape {np.shape(value)}")
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"{what} must be finite, got {arr.tolist()}")
    return arr


def quat_xyzw_to_wxyz(q: ArrayLike) -> FloatArray:
    """Pinocchio/Eigen order (x, y, z, w) → ours and MuJoCo's (w, x, y, z)."""
    x, y, z, w = _vec(q, 4, "quaternion")
    return np.array([w, x, y, z])


def quat_wxyz_to_xyzw(q: ArrayLike) -> FloatArray:
    """Ours and MuJoCo's order (w, x, y, z) → Pinocchio/Eigen order (x, y, z, w)."""
    w, x, y, z = _vec(q, 4, "quaternion")
    return np.array([x, y, z, w])


def _rot_y(a: float) -> FloatArray:
    c, s = math.cos(a), math.sin(a)
    return np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])


def _rot_z(a: float) -> FloatArray:
    c, s = math.cos(a), math.sin(a)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def _wrap(a: float) -> float:
    return math.atan2(math.sin(a), math.cos(a))
