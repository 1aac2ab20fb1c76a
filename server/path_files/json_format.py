"""JSON path files: waypoint lists or objects, or MATLAB's ``jsonencode`` of a struct."""

from __future__ import annotations

import json
import math
from typing import Any

from server.path_files.errors import PathError
from server.path_files.messages import preview, reason, type_name
from server.path_files.waypoints import DEFAULT_MAX_POINTS


class _JsonNumberError(ValueError):
    """Internal: a JSON number that is NaN, infinite or overflows to infinity."""


def _reject_constant(token: str) -> Any:
    """json parse_constant hook: NaN, Infinity and -Infinity are not JSON numbers."""
    raise _JsonNumberError(f"{token} is not a valid JSON number (NaN and Infinity are not allowed)")


def _finite_number(token: str) -> float:
    """json parse_float/parse_int hook: refuse numbers that overflow to infinity."""
    value = float(token)
    if not math.isfinite(value):
        raise _JsonNumberError(f"the number {preview(token)} is out of range")
    return value


def parse_json(text: str, where: str) -> Any:
    """Parse a JSON path document and return its waypoint rows (not yet validated)."""
    try:
        document = json.loads(
            text,
            parse_constant=_reject_constant,
            parse_float=_finite_number,
            parse_int=_finite_number,
        )
    except _JsonNumberError as exc:
        raise PathError(f"{where}: {exc}", "file") from None
    except json.JSONDecodeError as exc:
        raise PathError(
            f"{where}: invalid JSON: {exc.msg} at line {exc.lineno} column {exc.colno}", "file"
        ) from None
    except RecursionError:
        raise PathError(f"{where}: invalid JSON (nested too deeply)", "file") from None
    except ValueError as exc:
        raise PathError(f"{where}: invalid JSON ({reason(exc)})", "file") from None
    return _json_waypoints(document, where)


def _json_waypoints(document: Any, where: str) -> Any:
    """Return the rows of a JSON path document.

    Accepted: ``[[x, y], ...]``, ``[{"x": .., "y": ..}, ...]``, ``{"waypoints": [...]}`` and
    ``{"x": [...], "y": [...]}`` (MATLAB's ``jsonencode`` of a struct).
    """
    if isinstance(document, dict):
        if "waypoints" in document:
            document = document["waypoints"]
        elif "x" in document and "y" in document:
            return _json_columns(document["x"], document["y"], where)
        else:
            raise PathError(
                f"{where}: a JSON object needs a 'waypoints' list (or 'x' and 'y' lists)", "file"
            )
    if not isinstance(document, list):
        raise PathError(
            f"{where}: expected a JSON list of waypoints, got {_json_type(document)}", "file"
        )
    if len(document) > DEFAULT_MAX_POINTS:
        return document  # validate_waypoints reports the count
    return [
        _json_point(point, i, where) if isinstance(point, dict) else point
        for i, point in enumerate(document)
    ]


def _json_point(point: dict[str, Any], index: int, where: str) -> list[Any]:
    """Return [x, y] of a waypoint object (keys x/y or x_m/y_m; others are ignored)."""
    coords = []
    for axis in ("x", "y"):
        key = axis if axis in point else f"{axis}_m"
        if key not in point:
            raise PathError(f"{where}: waypoint {index} has no {axis!r} key", "waypoints", index)
        coords.append(point[key])
    return coords


def _json_columns(xs: Any, ys: Any, where: str) -> list[list[Any]]:
    """Zip {"x": [...], "y": [...]} (MATLAB's jsonencode of a struct) into rows."""
    xs = xs if isinstance(xs, list) else [xs]
    ys = ys if isinstance(ys, list) else [ys]
    if len(xs) != len(ys):
        raise PathError(f"{where}: 'x' has {len(xs)} values but 'y' has {len(ys)}", "waypoints")
    return [[x, y] for x, y in zip(xs, ys, strict=True)]


def _json_type(value: Any) -> str:
    """Name a JSON value's type for a message."""
    if value is None:
        return "null"
    if isinstance(value, bool):
        return "a boolean"
    if isinstance(value, str):
        return "a string"
    if isinstance(value, float):
        return "a number"
    return type_name(value)
