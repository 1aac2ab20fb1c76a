"""The rover's mission figures: path, steering, wheel speeds, chassis speed and attitude,
suspension, drive and steering torques, cross-track error."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from server.report.figure_style import (
    add_legend,
    desired_vs_actual,
    mark_phases,
    new_figure,
    plot_indices,
    save_figure,
    time_axes,
)
from server.report.metrics import signed_path_error
from server.report.telemetry_columns import (
    ATTITUDE,
    NEEDS,
    OMEGA,
    PHASE_DRIVING,
    STEER,
    TAU_DRIVE,
    TAU_STEER,
    FloatArray,
    Telemetry,
    n_rows,
    phase_codes,
    require_columns,
    telemetry_column,
)
from server.sim.names import CORNERS, WHEELS, bogie, rocker


def _driving_mask(telemetry: Telemetry, n: int) -> tuple[NDArray[np.bool_], str]:
    """Rows to take driving statistics over, and a note saying which rows they are."""
    codes = phase_codes(telemetry)
    if codes is not None:
        driving = codes == PHASE_DRIVING
        if driving.any():
            return driving, "driving phase"
    return np.ones(n, dtype=bool), "all samples"


def _rms_max(values: FloatArray) -> tuple[float, float] | None:
    finite = values[np.isfinite(values)]
    if finite.size == 0:
        return None
    return float(np.sqrt(np.mean(finite**2))), float(np.max(np.abs(finite)))


def plot_path_xy(
    telemetry: Telemetry,
    waypoints: FloatArray,
    out_dir: Path,
    sample_xy: tuple[float, float] | None = None,
) -> Path:
    """``path_xy.png``: desired path and numbered waypoints vs the driven path.

    Args:
        telemetry: needs ``x``, ``y`` [m]; ``cross_track`` [m] adds its RMS/max to the title.
        waypoints: (N, 2) desired path [m] in world x, y (further columns are ignored).
        out_dir: directory to write into (created if needed).
        sample_xy: the sample's world position [m], marked when given.
    """
    require_columns(telemetry, NEEDS["path_xy"], "path_xy")
    n = n_rows(telemetry)
    wp = np.asarray(waypoints, dtype=np.float64)
    if wp.ndim != 2 or wp.shape[1] < 2 or wp.shape[0] < 1:
        raise ValueError(f"waypoints must have shape (N, 2), got {wp.shape}")
    x_all, y_all = telemetry_column(telemetry, "x"), telemetry_column(telemetry, "y")
    idx = plot_indices(0, n)
    x, y = x_all[idx], y_all[idx]

    fig = new_figure((10.0, 7.0))
    ax = fig.add_subplot()
    ax.plot(wp[:, 0], wp[:, 1], "--", color="tab:orange", linewidth=1.5, label="desired path")
    ax.plot(wp[:, 0], wp[:, 1], "o", color="tab:orange", markersize=5, label="waypoints")
    for i, (wx, wy) in enumerate(wp[:, :2], start=1):
        ax.annotate(
            str(i),
            (float(wx), float(wy)),
            xytext=(4, 4),
            textcoords="offset points",
            fontsize=8,
            color="tab:orange",
        )
    ax.plot(x, y, "-", color="tab:blue", linewidth=1.8, label="actual path")
    finite = np.flatnonzero(np.isfinite(x_all) & np.isfinite(y_all))
    if finite.size:
        i0, i1 = int(finite[0]), int(finite[-1])
        ax.plot(x_all[i0], y_all[i0], "^", color="tab:green", markersize=10, label="start")
        ax.plot(x_all[i1], y_all[i1], "s", color="tab:red", markersize=9, label="end")
    if sample_xy is not None:
        ax.plot(
            float(sample_xy[0]),
            float(sample_xy[1]),
            "*",
            color="tab:purple",
            markersize=15,
            label="sample",
        )
    ax.set_aspect("equal", adjustable="datalim")
    ax.set_xlabel("x (east) [m]")
    ax.set_ylabel("y (north) [m]")
    ax.grid(True, alpha=0.4)
    add_legend(ax, loc="best")
    title = "Rover path: desired vs actual"
    if "cross_track" in telemetry:
        mask, note = _driving_mask(telemetry, n)
        stats = _rms_max(_cross_track(telemetry, waypoints)[mask])
        if stats is not None:
            title += f"\ncross-track error ({note}): RMS {stats[0]:.3f} m, max {stats[1]:.3f} m"
    ax.set_title(title)
    return save_figure(fig, out_dir, "path_xy.png")


def plot_steering(telemetry: Telemetry, out_dir: Path) -> Path:
    """``steering.png``: 2×2 corners (LF RF / LB RB), desired (dashed) vs actual [deg]."""
    require_columns(telemetry, NEEDS["steering"], "steering")
    n = n_rows(telemetry)
    fig = new_figure()
    desired_vs_actual(
        fig, telemetry, STEER, (2, 2), "deg", math.degrees(1.0), "Steering angles", (0, n)
    )
    return save_figure(fig, out_dir, "steering.png")


def plot_wheel_speeds(telemetry: Telemetry, out_dir: Path) -> Path:
    """``wheel_speeds.png``: 2×3 wheels (LF LM LB / RF RM RB), desired vs actual [rad/s]."""
    require_columns(telemetry, NEEDS["wheel_speeds"], "wheel_speeds")
    n = n_rows(telemetry)
    fig = new_figure()
    desired_vs_actual(fig, telemetry, OMEGA, (2, 3), "rad/s", 1.0, "Wheel speeds", (0, n))
    return save_figure(fig, out_dir, "wheel_speeds.png")


def plot_chassis_speed(telemetry: Telemetry, out_dir: Path) -> Path:
    """``chassis_speed.png``: forward speed v vs v_cmd [m/s], yaw rate [deg/s] below."""
    require_columns(telemetry, NEEDS["chassis_speed"], "chassis_speed")
    n = n_rows(telemetry)
    idx = plot_indices(0, n)
    t = telemetry_column(telemetry, "t")
    fig = new_figure()
    ax_v, ax_r = fig.subplots(2, 1, sharex=True)
    ax_v.plot(t[idx], telemetry_column(telemetry, "v")[idx], "-", color="tab:blue", label="actual")
    if "v_cmd" in telemetry:
        ax_v.plot(
            t[idx],
            telemetry_column(telemetry, "v_cmd")[idx],
            "--",
            color="tab:orange",
            label="desired",
        )
    ax_v.set_ylabel("forward speed [m/s]")
    ax_v.set_title("Chassis speed")
    add_legend(ax_v)
    ax_r.plot(t[idx], np.degrees(telemetry_column(telemetry, "yaw_rate")[idx]), color="tab:green")
    ax_r.set_ylabel("yaw rate [deg/s]")
    axes = [ax_v, ax_r]
    mark_phases(axes, t, phase_codes(telemetry), 0, n)
    time_axes(axes)
    return save_figure(fig, out_dir, "chassis_speed.png")


def plot_attitude(telemetry: Telemetry, out_dir: Path) -> Path:
    """``attitude.png``: roll, pitch and yaw [deg], three stacked axes (yaw unwrapped)."""
    require_columns(telemetry, NEEDS["attitude"], "attitude")
    n = n_rows(telemetry)
    idx = plot_indices(0, n)
    t = telemetry_column(telemetry, "t")
    fig = new_figure((10.0, 7.0))
    axes = list(fig.subplots(3, 1, sharex=True))
    colors = ("tab:blue", "tab:orange", "tab:green")
    for ax, name, color in zip(axes, ATTITUDE, colors, strict=True):
        values = telemetry_column(telemetry, name)
        label = name
        if name == "yaw" and bool(np.all(np.isfinite(values))):
            values = np.unwrap(values)
            label = "yaw (unwrapped)"
        ax.plot(t[idx], np.degrees(values[idx]), color=color)
        ax.set_ylabel(f"{label} [deg]")
    axes[0].set_title("Chassis attitude")
    mark_phases(axes, t, phase_codes(telemetry), 0, n)
    time_axes(axes)
    return save_figure(fig, out_dir, "attitude.png")


def plot_suspension(telemetry: Telemetry, out_dir: Path) -> Path:
    """``suspension.png``: rockers L/R on one axes (the differential makes them opposite),
    bogies L/R below [deg]."""
    require_columns(telemetry, NEEDS["suspension"], "suspension")
    n = n_rows(telemetry)
    idx = plot_indices(0, n)
    t = telemetry_column(telemetry, "t")
    fig = new_figure()
    ax_r, ax_b = fig.subplots(2, 1, sharex=True)
    rl, rr = (
        telemetry_column(telemetry, rocker("L"))[idx],
        telemetry_column(telemetry, rocker("R"))[idx],
    )
    ax_r.plot(t[idx], np.degrees(rl), color="tab:blue", label="rocker L")
    ax_r.plot(t[idx], np.degrees(rr), color="tab:red", label="rocker R")
    ax_r.plot(t[idx], np.degrees(rl + rr), ":", color="0.3", linewidth=1.0, label="rocker L + R")
    ax_r.set_ylabel("rocker angle [deg]")
    ax_r.set_title("Suspension (rocker-bogie)")
    add_legend(ax_r)
    ax_b.plot(
        t[idx],
        np.degrees(telemetry_column(telemetry, bogie("L"))[idx]),
        color="tab:blue",
        label="bogie L",
    )
    ax_b.plot(
        t[idx],
        np.degrees(telemetry_column(telemetry, bogie("R"))[idx]),
        color="tab:red",
        label="bogie R",
    )
    ax_b.set_ylabel("bogie angle [deg]")
    add_legend(ax_b)
    axes = [ax_r, ax_b]
    mark_phases(axes, t, phase_codes(telemetry), 0, n)
    time_axes(axes)
    return save_figure(fig, out_dir, "suspension.png")


def plot_torques(telemetry: Telemetry, out_dir: Path) -> Path:
    """``torques.png``: the six drive torques and the four steering torques [N·m]."""
    require_columns(telemetry, NEEDS["torques"], "torques")
    n = n_rows(telemetry)
    idx = plot_indices(0, n)
    t = telemetry_column(telemetry, "t")
    fig = new_figure()
    ax_d, ax_s = fig.subplots(2, 1, sharex=True)
    for name, wheel in zip(TAU_DRIVE, WHEELS, strict=True):
        style = "-" if wheel.startswith("L") else "--"
        ax_d.plot(t[idx], telemetry_column(telemetry, name)[idx], style, linewidth=1.0, label=wheel)
    ax_d.set_ylabel("drive torque [N·m]")
    ax_d.set_title("Wheel drive and steering torques")
    add_legend(ax_d, ncols=6)
    for name, corner in zip(TAU_STEER, CORNERS, strict=True):
        ax_s.plot(t[idx], telemetry_column(telemetry, name)[idx], linewidth=1.0, label=corner)
    ax_s.set_ylabel("steering torque [N·m]")
    add_legend(ax_s, ncols=4)
    axes = [ax_d, ax_s]
    mark_phases(axes, t, phase_codes(telemetry), 0, n)
    time_axes(axes)
    return save_figure(fig, out_dir, "torques.png")


def _cross_track(telemetry: Telemetry, waypoints: FloatArray | None) -> FloatArray:
    """The cross-track error of each row [m]: the metrics' (``signed_path_error``, the
    overshoot past the path's end included) when the path is known, else the telemetry's."""
    side = telemetry_column(telemetry, "cross_track")
    if waypoints is None or "x" not in telemetry or "y" not in telemetry:
        return side
    x, y = telemetry_column(telemetry, "x"), telemetry_column(telemetry, "y")
    return signed_path_error(x, y, side, np.asarray(waypoints, dtype=np.float64)[:, :2])


def plot_cross_track(
    telemetry: Telemetry, out_dir: Path, waypoints: FloatArray | None = None
) -> Path:
    """``cross_track.png``: cross-track error [m] with ±RMS lines (RMS over the driving
    phase when ``phase`` marks one, else over every sample); with the desired path
    ``waypoints`` (N, 2) [m], the same error as the metrics (``_cross_track``)."""
    require_columns(telemetry, NEEDS["cross_track"], "cross_track")
    n = n_rows(telemetry)
    idx = plot_indices(0, n)
    t = telemetry_column(telemetry, "t")
    e = _cross_track(telemetry, waypoints)
    fig = new_figure()
    ax = fig.add_subplot()
    ax.plot(t[idx], e[idx], color="tab:blue", label="cross-track error")
    ax.axhline(0.0, color="0.3", linewidth=0.8)
    mask, note = _driving_mask(telemetry, n)
    stats = _rms_max(e[mask])
    title = "Cross-track error"
    if stats is not None:
        rms, peak = stats
        ax.axhline(rms, color="tab:red", linestyle="--", linewidth=1.0, label=f"±RMS ({note})")
        ax.axhline(-rms, color="tab:red", linestyle="--", linewidth=1.0)
        title += f": RMS {rms:.3f} m, max {peak:.3f} m ({note})"
    ax.set_ylabel("cross-track error [m]")
    ax.set_title(title)
    add_legend(ax)
    mark_phases([ax], t, phase_codes(telemetry), 0, n)
    time_axes([ax])
    return save_figure(fig, out_dir, "cross_track.png")
