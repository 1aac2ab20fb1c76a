"""Waypoint validation: :func:`validate_waypoints`, the check every loader ends in."""

from __future__ import annotations

import numbers
from collections.abc import Sequence
from typing import Any, Final

import numpy as np
from numpy.typing import ArrayLike, NDArray

from server.path_files.errors import PathError
from server.path_files.messages import preview, type_name

DEFAULT_MAX_POINTS: Final = 10_000
"""Default upper bound on the number of waypoints in a path."""

MIN_SEPARATION_M: Final = 1e-6
"""Consecutive waypoints closer than this [m] are refused as repeats."""


def validate_waypoints(
    points: ArrayLike, *, max_points: int = DEFAULT_MAX_POINTS
) -> NDArray[np.float64]:
    """Check a waypoint list and return it as a fresh (N, 2) float64 array [m].

    Each row must hold 2 numbers (x, y) or 3 (x, y, z); z is checked, then dropped.
    Refused, with :class:`PathError`: non-numeric values (booleans are not numbers), wrong
    shapes, NaN or infinite values, fewer than 2 or more than ``max_points`` waypoints, and
    consecutive waypoints closer than :data:`MIN_SEPARATION_M`.  Where a single waypoint
    is at fault, ``err.index`` is its 0-based index.
    """
    if max_points < 2:
        raise ValueError(f"max_points must be at least 2, got {max_points}")
    rows = _point_rows(points, max_points)
    _check_finite(rows)
    xy = rows[:, :2].copy()
    _check_no_repeats(xy)
    return xy


def _point_rows(points: ArrayLike, max_points: int) -> NDArray[np.float64]:
    """Convert waypoints to an (N, 2) or (N, 3) float64 array, checking types and counts."""
    if isinstance(points, np.ndarray):
        return _rows_from_array(points, max_points)
    if isinstance(points, Sequence) and not isinstance(points, str | bytes | bytearray):
        return _rows_from_sequence(points, max_points)
    if hasattr(points, "__array__"):
        try:
            array = np.asarray(points)
        except (TypeError, ValueError) as exc:
            raise PathError(
                f"waypoints could not be read as an array ({exc})", "waypoints"
            ) from exc
        return _rows_from_array(array, max_points)
    raise PathError(
        f"waypoints must be a list of [x, y] or [x, y, z] rows, got {type_name(points)}",
        "waypoints",
    )


def _rows_from_array(array: NDArray[Any], max_points: int) -> NDArray[np.float64]:
    """Check a NumPy array of waypoints and return a float64 copy."""
    if array.ndim == 0:
        raise PathError(
            "waypoints must be a list of [x, y] or [x, y, z] rows, got a scalar", "waypoints"
        )
    if array.dtype.kind == "O":
        return _rows_from_sequence(array.tolist(), max_points)
    if array.dtype.kind == "b":
        raise PathError("waypoints must be numbers, not booleans", "waypoints")
    if array.dtype.kind == "c":
        raise PathError("waypoints must be real numbers, not complex", "waypoints")
    if array.dtype.kind not in "iuf":
        raise PathError(f"waypoints must be numbers, got values of type {array.dtype}", "waypoints")
    if array.size == 0:
        _check_count(0, max_points)
    if array.ndim != 2 or array.shape[1] not in (2, 3):
        raise PathError(
            f"waypoints must have shape (N, 2) or (N, 3), got {tuple(array.shape)}", "waypoints"
        )
    _check_count(array.shape[0], max_points)
    with np.errstate(over="ignore", invalid="ignore"):
        return array.astype(np.float64)


def _rows_from_sequence(seq: Sequence[Any], max_points: int) -> NDArray[np.float64]:
    """Check a list of rows element by element (so a bool or a string is never coerced)."""
    _check_count(len(seq), max_points)
    rows = np.zeros((len(seq), 3), dtype=np.float64)
    width = 2
    for i, row in enumerate(seq):
        values = _row_values(row, i)
        rows[i, : len(values)] = values
        width = max(width, len(values))
    return rows[:, :width]


def _row_values(row: Any, index: int) -> list[float]:
    """Return the 2 or 3 numbers of one waypoint row."""
    if isinstance(row, np.ndarray):
        row = row.tolist()
    if not isinstance(row, Sequence) or isinstance(row, str | bytes | bytearray):
        raise PathError(
            f"waypoint {index} must be a list of 2 or 3 numbers, got {type_name(row)}",
            "waypoints",
            index,
        )
    if len(row) not in (2, 3):
        raise PathError(
            f"waypoint {index} has {len(row)} values; expected 2 (x, y) or 3 (x, y, z)",
            "waypoints",
            index,
        )
    return [_real(value, index) for value in row]


def _real(value: Any, index: int) -> float:
    """Return a waypoint coordinate as float; booleans and non-numbers are refused."""
    if isinstance(value, bool | np.bool_):
        raise PathError(
            f"waypoint {index}: {value!r} is a boolean, not a number", "waypoints", index
        )
    if not isinstance(value, numbers.Real):
        raise PathError(f"waypoint {index}: {preview(value)} is not a number", "waypoints", index)
    try:
        return float(value)
    except (OverflowError, TypeError, ValueError):
        raise PathError(
            f"waypoint {index}: {preview(value)} is out of range", "waypoints", index
        ) from None


def _check_count(count: int, max_points: int) -> None:
    """Refuse fewer than 2 or more than ``max_points`` waypoints."""
    if count < 2:
        raise PathError(f"a path needs at least 2 waypoints, got {count}", "waypoints")
    if count > max_points:
        raise PathError(f"a path may have at most {max_points} waypoints, got {count}", "waypoints")


def _check_finite(rows: NDArray[np.float64]) -> None:
    """Refuse NaN and ±inf, naming the first waypoint that holds one."""
    finite = np.isfinite(rows)
    if finite.all():
        return
    index = int(np.flatnonzero(~finite.all(axis=1))[0])
    axis = int(np.flatnonzero(~finite[index])[0])
    raise PathError(
        f"waypoint {index}: {'xyz'[axis]} is {rows[index, axis]} "
        "(NaN and infinity are not allowed)",
        "waypoints",
        index,
    )


def _check_no_repeats(xy: NDArray[np.float64]) -> None:
    """Refuse consecutive waypoints closer than MIN_SEPARATION_M, naming the repeat."""
    with np.errstate(over="ignore", invalid="ignore"):
        steps = np.hypot(np.diff(xy[:, 0]), np.diff(xy[:, 1]))
    close = np.flatnonzero(steps < MIN_SEPARATION_M)
    if close.size:
        index = int(close[0]) + 1
        raise PathError(
            f"waypoint {index} repeats waypoint {index - 1} (closer than "
            f"{MIN_SEPARATION_M:g} m); remove the duplicate",
            "waypoints",
            index,
        )


def validated(raw: Any, where: str, lines: Sequence[int] | None = None) -> NDArray[np.float64]:
    """Run validate_waypoints, prefixing errors with the file (and the line, for tables)."""
    try:
        return validate_waypoints(raw)
    except PathError as err:
        line = ""
        if lines is not None and err.index is not None and err.index < len(lines):
            line = f"line {lines[err.index]}: "
        raise PathError(f"{where}: {line}{err.message}", err.field, err.index) from None
