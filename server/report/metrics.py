"""A run's figures of merit, computed from its telemetry alone (headless or served alike)."""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any

import numpy as np
from numpy.typing import NDArray

from server.control.drive_controller import STOPPED_SPEED_MPS
from server.sim.names import WHEELS, rocker
from server.twin.telemetry import PHASES

DRIVING = float(PHASES.index("driving"))


def distance_to_polyline(
    px: NDArray[np.float64], py: NDArray[np.float64], waypoints: NDArray[np.float64]
) -> NDArray[np.float64]:
    """Unsigned distance [m] from each point to the polyline through ``waypoints`` (N, 2).

    For each segment a→b the closest point is a + clip(((p−a)·(b−a))/|b−a|², 0, 1)·(b−a).
    """
    a = waypoints[:-1]
    ab = waypoints[1:] - a
    length2 = np.maximum(np.einsum("ij,ij->i", ab, ab), 1e-18)
    rx = px[:, None] - a[None, :, 0]
    ry = py[:, None] - a[None, :, 1]
    u = np.clip((rx * ab[None, :, 0] + ry * ab[None, :, 1]) / length2[None, :], 0.0, 1.0)
    dx = rx - u * ab[None, :, 0]
    dy = ry - u * ab[None, :, 1]
    result: NDArray[np.float64] = np.sqrt(dx * dx + dy * dy).min(axis=1)
    return result


def signed_path_error(
    px: NDArray[np.float64],
    py: NDArray[np.float64],
    side: NDArray[np.float64],
    waypoints: NDArray[np.float64],
) -> NDArray[np.float64]:
    """The metrics' cross-track error with a side [m]: ``distance_to_polyline`` signed like
    ``side`` (the telemetry's ``cross_track``, > 0 = rover left of the path).

    It equals the telemetry's ``cross_track`` along the path; past the path's end the
    controller measures the lateral offset alone, this the distance to the end point (the
    overshoot counts), as ``cross_track_rms_m`` and ``cross_track_max_m`` do."""
    out: NDArray[np.float64] = np.copysign(distance_to_polyline(px, py, waypoints), side)
    return out


def path_length(waypoints: NDArray[np.float64]) -> float:
    """Length of the polyline [m]."""
    return float(np.linalg.norm(np.diff(waypoints, axis=0), axis=1).sum())


def _finite(value: float) -> float | None:
    return value if math.isfinite(value) else None


def drive_metrics(
    columns: Mapping[str, NDArray[np.float64]],
    waypoints: NDArray[np.float64],
    *,
    goal_radius_m: float,
    wall_time_s: float,
    final_mode: str,
    arrived: bool | None = None,
) -> dict[str, Any]:
    """Tracking, goal, contact and speed figures of the drive (see docs/metrics.md).

    Cross-track error is the distance from the chassis centre to the desired polyline over the
    rows in the driving phase; ``reached_goal`` means the drive ended at the goal (``arrived``;
    by default: the final mode is done) stopped (|v| < ``STOPPED_SPEED_MPS``) within
    ``goal_radius_m`` of the last waypoint.
    """
    if arrived is None:
        arrived = final_mode == "done"
    t = columns["t"]
    driving = columns["phase"] == DRIVING
    x, y = columns["x"], columns["y"]
    xd, yd = x[driving], y[driving]
    ct = distance_to_polyline(xd, yd, waypoints) if xd.size else np.zeros(1)
    end = int(np.flatnonzero(driving)[-1]) + 1 if driving.any() else len(t) - 1
    end = min(end, len(t) - 1)
    final_err = math.hypot(x[end] - waypoints[-1, 0], y[end] - waypoints[-1, 1])
    final_speed = abs(float(columns["v"][end]))
    drive_time = float(t[driving][-1] - t[driving][0]) if driving.sum() > 1 else 0.0
    driven = float(np.hypot(np.diff(xd), np.diff(yd)).sum()) if xd.size > 1 else 0.0
    sim_time = float(t[-1] - t[0]) if len(t) else 0.0
    contact = {
        w: float(columns[f"contact_{w}"][driving].mean()) if driving.any() else 0.0 for w in WHEELS
    }
    rl, rr = columns[rocker("L")][driving], columns[rocker("R")][driving]
    return {
        "final_mode": final_mode,
        "reached_goal": bool(
            arrived and final_err <= goal_radius_m and final_speed < STOPPED_SPEED_MPS
        ),
        "cross_track_rms_m": float(np.sqrt(np.mean(ct * ct))),
        "cross_track_max_m": float(ct.max()),
        "final_position_error_m": final_err,
        "final_speed_mps": final_speed,
        "goal_radius_m": goal_radius_m,
        "path_length_m": path_length(waypoints),
        "distance_driven_m": driven,
        "drive_time_s": drive_time,
        "mean_speed_mps": driven / drive_time if drive_time > 0 else 0.0,
        "max_speed_mps": float(np.abs(columns["v"]).max()),
        "max_abs_roll_rad": float(np.abs(columns["roll"]).max()),
        "max_abs_pitch_rad": float(np.abs(columns["pitch"]).max()),
        "rocker_range_rad": float(np.ptp(rl)) if rl.size else 0.0,
        "rocker_sum_max_rad": float(np.abs(rl + rr).max()) if rl.size else 0.0,
        "wheel_contact_fraction": contact,
        "min_wheel_contact_fraction": min(contact.values()),
        "sim_time_s": sim_time,
        "wall_time_s": wall_time_s,
        "real_time_factor": _finite(sim_time / wall_time_s) if wall_time_s > 0 else None,
        "control_steps": len(t),
    }
