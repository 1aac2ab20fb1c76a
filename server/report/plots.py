"""PNG figures of a mission from its telemetry, after the seed example's reported results.

Every figure is drawn on a bare :class:`matplotlib.figure.Figure` (Agg canvas, no pyplot): no
global figure registry, safe to call from any thread. Input telemetry maps a column name to a 1-D
float array with one entry per control step; all columns have the same length. Columns are in SI
units and radians; angles are drawn in degrees and time in seconds.

Long runs are decimated for drawing only (a fixed stride, at most :data:`MAX_POINTS` points per
line, always keeping the last sample); statistics such as the cross-track RMS use every sample.
The caller's arrays are never modified.

Each ``plot_*`` function writes one file into ``out_dir`` and returns its path; it raises
:class:`KeyError` naming the columns it needs and cannot find. :func:`write_all_plots` writes
every figure whose columns are present (``t``, ``x`` and ``y`` are always required).
"""

from __future__ import annotations

import logging
import math
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any, Final

import numpy as np
from matplotlib.axes import Axes
from matplotlib.figure import Figure
from numpy.typing import NDArray

__all__ = [
    "ARM_COLUMNS",
    "CORE_COLUMNS",
    "MAX_POINTS",
    "PHASE_NAMES",
    "plot_arm_ee_path",
    "plot_arm_joints",
    "plot_arm_torques",
    "plot_attitude",
    "plot_chassis_speed",
    "plot_cross_track",
    "plot_path_xy",
    "plot_steering",
    "plot_suspension",
    "plot_torques",
    "plot_wheel_speeds",
    "write_all_plots",
]

_log = logging.getLogger(__name__)

Telemetry = Mapping[str, NDArray[np.float64]]
FloatArray = NDArray[np.float64]

MAX_POINTS: Final = 5000
"""Most points drawn per line; longer series are subsampled with a fixed stride."""

FIGSIZE: Final = (10.0, 6.0)  # [in]
DPI: Final = 110

PHASE_IDLE: Final = 0
PHASE_DRIVING: Final = 1
PHASE_ARM: Final = 2
PHASE_DONE: Final = 3
PHASE_FAILED: Final = 4
PHASE_NAMES: Final[Mapping[int, str]] = {
    PHASE_IDLE: "idle",
    PHASE_DRIVING: "driving",
    PHASE_ARM: "arm",
    PHASE_DONE: "done",
    PHASE_FAILED: "failed",
}
_PHASE_COLORS: Final[Mapping[int, str]] = {
    PHASE_IDLE: "0.4",
    PHASE_DRIVING: "tab:green",
    PHASE_ARM: "tab:purple",
    PHASE_DONE: "tab:blue",
    PHASE_FAILED: "tab:red",
}
_MAX_PHASE_MARKS: Final = 20

CORNERS: Final = ("LF", "RF", "LB", "RB")
"""Steering corners, in the project's corner order (also the 2×2 subplot order)."""
WHEELS: Final = ("LF", "LM", "LB", "RF", "RM", "RB")
"""Wheels, in the project's wheel order (left row then right row of the 2×3 subplots)."""
JOINTS: Final = tuple(f"q{i}" for i in range(1, 7))

CORE_COLUMNS: Final = ("t", "x", "y")
"""Columns :func:`write_all_plots` cannot do without."""

_STEER: Final = tuple(f"steer_{c}" for c in CORNERS)
_OMEGA: Final = tuple(f"omega_{w}" for w in WHEELS)
_TAU_DRIVE: Final = tuple(f"tau_drive_{w}" for w in WHEELS)
_TAU_STEER: Final = tuple(f"tau_steer_{c}" for c in CORNERS)
_SUSPENSION: Final = ("rocker_L", "rocker_R", "bogie_L", "bogie_R")
_ATTITUDE: Final = ("roll", "pitch", "yaw")
_EE: Final = ("ee_x", "ee_y", "ee_z")
_TAU_ARM: Final = tuple(f"tau_{q}" for q in JOINTS)

ARM_COLUMNS: Final = (*JOINTS, *_TAU_ARM, *_EE)
"""Arm columns; the arm figures are skipped when theirs are absent."""

# Required columns of each figure (``*_cmd`` companions are drawn when present).
_NEEDS: Final[Mapping[str, tuple[str, ...]]] = {
    "path_xy": ("x", "y"),
    "steering": ("t", *_STEER),
    "wheel_speeds": ("t", *_OMEGA),
    "chassis_speed": ("t", "v", "yaw_rate"),
    "attitude": ("t", *_ATTITUDE),
    "suspension": ("t", *_SUSPENSION),
    "torques": ("t", *_TAU_DRIVE, *_TAU_STEER),
    "cross_track": ("t", "cross_track"),
    "arm_ee_path": _EE,
    "arm_joints": ("t", *JOINTS),
    "arm_torques": ("t", *_TAU_ARM),
}
_ARM_FIGURES: Final = frozenset({"arm_ee_path", "arm_joints", "arm_torques"})


# --------------------------------------------------------------------------- helpers


def _require(telemetry: Telemetry, columns: Sequence[str], figure: str) -> None:
    """Raise :class:`KeyError` naming every column of ``columns`` missing from ``telemetry``."""
    missing = [c for c in columns if c not in telemetry]
    if missing:
        raise KeyError(f"{figure}: telemetry lacks column(s) {', '.join(map(repr, missing))}")


def _has(telemetry: Telemetry, columns: Sequence[str]) -> bool:
    return all(c in telemetry for c in columns)


def _n_rows(telemetry: Telemetry) -> int:
    """Validate that every column is 1-D and of one length; return that length."""
    if not telemetry:
        raise ValueError("telemetry is empty")
    n: int | None = None
    first = ""
    for name, values in telemetry.items():
        arr = np.asarray(values)
        if arr.ndim != 1:
            raise ValueError(f"telemetry column {name!r} must be 1-D, got shape {arr.shape}")
        if n is None:
            n, first = arr.shape[0], name
        elif arr.shape[0] != n:
            raise ValueError(
                f"telemetry column {name!r} has {arr.shape[0]} rows, "
                f"but {first!r} has {n}; all columns must have the same length"
            )
    assert n is not None
    if n == 0:
        raise ValueError("telemetry has no rows")
    return n


def _col(telemetry: Telemetry, name: str) -> FloatArray:
    """A float view (or copy) of a column; never written to."""
    return np.asarray(telemetry[name], dtype=np.float64)


def _indices(start: int, stop: int) -> NDArray[np.intp]:
    """Row indices in ``[start, stop)`` to draw: at most :data:`MAX_POINTS`, last one kept."""
    count = stop - start
    if count <= MAX_POINTS:
        return np.arange(start, stop, dtype=np.intp)
    stride = math.ceil((count - 1) / (MAX_POINTS - 1))
    idx = np.arange(start, stop, stride, dtype=np.intp)
    if idx[-1] != stop - 1:
        idx = np.append(idx, stop - 1)
    return idx


def _phase_codes(telemetry: Telemetry) -> NDArray[np.int64] | None:
    if "phase" not in telemetry:
        return None
    phase = _col(telemetry, "phase")
    return np.where(np.isfinite(phase), np.rint(phase), -1.0).astype(np.int64)


def _arm_window(telemetry: Telemetry, n: int) -> tuple[int, int]:
    """Rows ``[start, stop)`` spanning the arm phase, or all rows without one."""
    codes = _phase_codes(telemetry)
    if codes is None:
        return 0, n
    arm = np.flatnonzero(codes == PHASE_ARM)
    if arm.size == 0:
        return 0, n
    return int(arm[0]), int(arm[-1]) + 1


def _driving_mask(telemetry: Telemetry, n: int) -> tuple[NDArray[np.bool_], str]:
    """Rows to take driving statistics over, and a note saying which rows they are."""
    codes = _phase_codes(telemetry)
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


def _new_figure(figsize: tuple[float, float] = FIGSIZE) -> Figure:
    return Figure(figsize=figsize, dpi=DPI, layout="constrained")


def _save(fig: Figure, out_dir: Path, name: str) -> Path:
    out_dir.mkdir(parents=True, exist_ok=True)
    path = out_dir / name
    try:
        fig.savefig(path, format="png", dpi=DPI)
    finally:
        fig.clear()
    return path


def _mark_phases(
    axes: Sequence[Axes],
    t: FloatArray,
    codes: NDArray[np.int64] | None,
    start: int,
    stop: int,
    labelled: Sequence[Axes] | None = None,
) -> None:
    """Dotted vertical lines where the phase changes inside rows ``[start, stop)``.

    The arm phase is also lightly shaded. The ``labelled`` axes (default: the first one) name
    each new phase with a tick on their top edge, clear of the data and the legend.
    """
    if codes is None or stop - start < 1:
        return
    seg = codes[start:stop]
    changes = np.flatnonzero(seg[1:] != seg[:-1]) + 1
    if changes.size > _MAX_PHASE_MARKS:
        changes = changes[:_MAX_PHASE_MARKS]
    bounds = [0, *changes.tolist(), seg.size]
    ticks: list[float] = []
    names: list[str] = []
    colors: list[str] = []
    for k in range(len(bounds) - 1):
        i0, i1 = bounds[k], bounds[k + 1]
        code = int(seg[i0])
        t0 = float(t[start + i0])
        t1 = float(t[start + i1 - 1])
        color = _PHASE_COLORS.get(code, "0.5")
        for ax in axes:
            if code == PHASE_ARM:
                ax.axvspan(t0, t1, color=color, alpha=0.07, linewidth=0)
            if k > 0:
                ax.axvline(t0, color=color, linestyle=":", linewidth=1.3)
        if k > 0:
            ticks.append(t0)
            names.append(PHASE_NAMES.get(code, f"phase {code}"))
            colors.append(color)
    if not ticks:
        return
    for ax in labelled if labelled is not None else axes[:1]:
        top = ax.secondary_xaxis("top")
        top.set_xticks(ticks, names, fontsize=8)
        top.tick_params(axis="x", length=3, pad=1)
        for label, color in zip(top.get_xticklabels(), colors, strict=True):
            label.set_color(color)


def _time_axes(axes: Sequence[Axes]) -> None:
    for ax in axes:
        ax.grid(True, alpha=0.4)
    axes[-1].set_xlabel("time [s]")


def _legend(ax: Axes, **kwargs: Any) -> None:
    # An explicit location: "best" is slow with thousands of points.
    ax.legend(loc=kwargs.pop("loc", "upper right"), fontsize=8, framealpha=0.8, **kwargs)


def _desired_vs_actual(
    fig: Figure,
    telemetry: Telemetry,
    names: Sequence[str],
    grid: tuple[int, int],
    unit: str,
    scale: float,
    title: str,
    window: tuple[int, int],
) -> None:
    """One subplot per column: actual (solid) and ``<name>_cmd`` (dashed) when present."""
    start, stop = window
    idx = _indices(start, stop)
    t = _col(telemetry, "t")[idx]
    axes_grid = fig.subplots(*grid, sharex=True, squeeze=False)
    flat: list[Axes] = [ax for row in axes_grid for ax in row]
    codes = _phase_codes(telemetry)
    for ax, name in zip(flat, names, strict=True):
        cmd = f"{name}_cmd"
        ax.plot(t, _col(telemetry, name)[idx] * scale, "-", color="tab:blue", label="actual")
        if cmd in telemetry:  # dashed, on top, so it shows where the two agree
            ax.plot(t, _col(telemetry, cmd)[idx] * scale, "--", color="tab:orange", label="desired")
        ax.set_ylabel(f"{name} [{unit}]")
        ax.grid(True, alpha=0.4)
    _mark_phases(flat, _col(telemetry, "t"), codes, start, stop, labelled=list(axes_grid[0]))
    for ax in axes_grid[-1]:
        ax.set_xlabel("time [s]")
    _legend(flat[0])
    fig.suptitle(title)


# --------------------------------------------------------------------------- figures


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
    _require(telemetry, _NEEDS["path_xy"], "path_xy")
    n = _n_rows(telemetry)
    wp = np.asarray(waypoints, dtype=np.float64)
    if wp.ndim != 2 or wp.shape[1] < 2 or wp.shape[0] < 1:
        raise ValueError(f"waypoints must have shape (N, 2), got {wp.shape}")
    x_all, y_all = _col(telemetry, "x"), _col(telemetry, "y")
    idx = _indices(0, n)
    x, y = x_all[idx], y_all[idx]

    fig = _new_figure((10.0, 7.0))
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
    _legend(ax, loc="best")
    title = "Rover path: desired vs actual"
    if "cross_track" in telemetry:
        mask, note = _driving_mask(telemetry, n)
        stats = _rms_max(_col(telemetry, "cross_track")[mask])
        if stats is not None:
            title += f"\ncross-track error ({note}): RMS {stats[0]:.3f} m, max {stats[1]:.3f} m"
    ax.set_title(title)
    return _save(fig, out_dir, "path_xy.png")


def plot_steering(telemetry: Telemetry, out_dir: Path) -> Path:
    """``steering.png``: 2×2 corners (LF RF / LB RB), desired (dashed) vs actual [deg]."""
    _require(telemetry, _NEEDS["steering"], "steering")
    n = _n_rows(telemetry)
    fig = _new_figure()
    _desired_vs_actual(
        fig, telemetry, _STEER, (2, 2), "deg", math.degrees(1.0), "Steering angles", (0, n)
    )
    return _save(fig, out_dir, "steering.png")


def plot_wheel_speeds(telemetry: Telemetry, out_dir: Path) -> Path:
    """``wheel_speeds.png``: 2×3 wheels (LF LM LB / RF RM RB), desired vs actual [rad/s]."""
    _require(telemetry, _NEEDS["wheel_speeds"], "wheel_speeds")
    n = _n_rows(telemetry)
    fig = _new_figure()
    _desired_vs_actual(fig, telemetry, _OMEGA, (2, 3), "rad/s", 1.0, "Wheel speeds", (0, n))
    return _save(fig, out_dir, "wheel_speeds.png")


def plot_chassis_speed(telemetry: Telemetry, out_dir: Path) -> Path:
    """``chassis_speed.png``: forward speed v vs v_cmd [m/s], yaw rate [deg/s] below."""
    _require(telemetry, _NEEDS["chassis_speed"], "chassis_speed")
    n = _n_rows(telemetry)
    idx = _indices(0, n)
    t = _col(telemetry, "t")
    fig = _new_figure()
    ax_v, ax_r = fig.subplots(2, 1, sharex=True)
    ax_v.plot(t[idx], _col(telemetry, "v")[idx], "-", color="tab:blue", label="actual")
    if "v_cmd" in telemetry:
        ax_v.plot(t[idx], _col(telemetry, "v_cmd")[idx], "--", color="tab:orange", label="desired")
    ax_v.set_ylabel("forward speed [m/s]")
    ax_v.set_title("Chassis speed")
    _legend(ax_v)
    ax_r.plot(t[idx], np.degrees(_col(telemetry, "yaw_rate")[idx]), color="tab:green")
    ax_r.set_ylabel("yaw rate [deg/s]")
    axes = [ax_v, ax_r]
    _mark_phases(axes, t, _phase_codes(telemetry), 0, n)
    _time_axes(axes)
    return _save(fig, out_dir, "chassis_speed.png")


def plot_attitude(telemetry: Telemetry, out_dir: Path) -> Path:
    """``attitude.png``: roll, pitch and yaw [deg], three stacked axes (yaw unwrapped)."""
    _require(telemetry, _NEEDS["attitude"], "attitude")
    n = _n_rows(telemetry)
    idx = _indices(0, n)
    t = _col(telemetry, "t")
    fig = _new_figure((10.0, 7.0))
    axes = list(fig.subplots(3, 1, sharex=True))
    colors = ("tab:blue", "tab:orange", "tab:green")
    for ax, name, color in zip(axes, _ATTITUDE, colors, strict=True):
        values = _col(telemetry, name)
        label = name
        if name == "yaw" and bool(np.all(np.isfinite(values))):
            values = np.unwrap(values)
            label = "yaw (unwrapped)"
        ax.plot(t[idx], np.degrees(values[idx]), color=color)
        ax.set_ylabel(f"{label} [deg]")
    axes[0].set_title("Chassis attitude")
    _mark_phases(axes, t, _phase_codes(telemetry), 0, n)
    _time_axes(axes)
    return _save(fig, out_dir, "attitude.png")


def plot_suspension(telemetry: Telemetry, out_dir: Path) -> Path:
    """``suspension.png``: rockers L/R on one axes (the differential makes them opposite),
    bogies L/R below [deg]."""
    _require(telemetry, _NEEDS["suspension"], "suspension")
    n = _n_rows(telemetry)
    idx = _indices(0, n)
    t = _col(telemetry, "t")
    fig = _new_figure()
    ax_r, ax_b = fig.subplots(2, 1, sharex=True)
    rl, rr = _col(telemetry, "rocker_L")[idx], _col(telemetry, "rocker_R")[idx]
    ax_r.plot(t[idx], np.degrees(rl), color="tab:blue", label="rocker L")
    ax_r.plot(t[idx], np.degrees(rr), color="tab:red", label="rocker R")
    ax_r.plot(t[idx], np.degrees(rl + rr), ":", color="0.3", linewidth=1.0, label="rocker L + R")
    ax_r.set_ylabel("rocker angle [deg]")
    ax_r.set_title("Suspension (rocker-bogie)")
    _legend(ax_r)
    ax_b.plot(
        t[idx], np.degrees(_col(telemetry, "bogie_L")[idx]), color="tab:blue", label="bogie L"
    )
    ax_b.plot(t[idx], np.degrees(_col(telemetry, "bogie_R")[idx]), color="tab:red", label="bogie R")
    ax_b.set_ylabel("bogie angle [deg]")
    _legend(ax_b)
    axes = [ax_r, ax_b]
    _mark_phases(axes, t, _phase_codes(telemetry), 0, n)
    _time_axes(axes)
    return _save(fig, out_dir, "suspension.png")


def plot_torques(telemetry: Telemetry, out_dir: Path) -> Path:
    """``torques.png``: the six drive torques and the four steering torques [N·m]."""
    _require(telemetry, _NEEDS["torques"], "torques")
    n = _n_rows(telemetry)
    idx = _indices(0, n)
    t = _col(telemetry, "t")
    fig = _new_figure()
    ax_d, ax_s = fig.subplots(2, 1, sharex=True)
    for name, wheel in zip(_TAU_DRIVE, WHEELS, strict=True):
        style = "-" if wheel.startswith("L") else "--"
        ax_d.plot(t[idx], _col(telemetry, name)[idx], style, linewidth=1.0, label=wheel)
    ax_d.set_ylabel("drive torque [N·m]")
    ax_d.set_title("Wheel drive and steering torques")
    _legend(ax_d, ncols=6)
    for name, corner in zip(_TAU_STEER, CORNERS, strict=True):
        ax_s.plot(t[idx], _col(telemetry, name)[idx], linewidth=1.0, label=corner)
    ax_s.set_ylabel("steering torque [N·m]")
    _legend(ax_s, ncols=4)
    axes = [ax_d, ax_s]
    _mark_phases(axes, t, _phase_codes(telemetry), 0, n)
    _time_axes(axes)
    return _save(fig, out_dir, "torques.png")


def plot_cross_track(telemetry: Telemetry, out_dir: Path) -> Path:
    """``cross_track.png``: cross-track error [m] with ±RMS lines (RMS over the driving
    phase when ``phase`` marks one, else over every sample)."""
    _require(telemetry, _NEEDS["cross_track"], "cross_track")
    n = _n_rows(telemetry)
    idx = _indices(0, n)
    t = _col(telemetry, "t")
    e = _col(telemetry, "cross_track")
    fig = _new_figure()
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
    _legend(ax)
    _mark_phases([ax], t, _phase_codes(telemetry), 0, n)
    _time_axes([ax])
    return _save(fig, out_dir, "cross_track.png")


_WAYPOINT_MARKS: Final = ((0, "home", "o", "tab:green"), (3, "grab", "v", "tab:red"))
_STORE_MARK: Final = (5, "store", "s", "tab:blue")


def plot_arm_ee_path(
    telemetry: Telemetry, out_dir: Path, arm_waypoints: FloatArray | None = None
) -> Path:
    """``arm_ee_path.png``: 3-D end-effector path [m] in the arm-base frame.

    Args:
        telemetry: needs ``ee_x``, ``ee_y``, ``ee_z``; drawn over the arm phase when ``phase``
            marks one, else over every row.
        out_dir: directory to write into.
        arm_waypoints: (M, 3) task-space waypoints [m] in the arm-base frame (6 in the seed),
            numbered in order; 1 home, 4 grab and 6 store are marked.
    """
    _require(telemetry, _NEEDS["arm_ee_path"], "arm_ee_path")
    n = _n_rows(telemetry)
    start, stop = _arm_window(telemetry, n)
    idx = _indices(start, stop)
    pts = np.column_stack([_col(telemetry, c)[idx] for c in _EE])

    fig = _new_figure((9.0, 7.5))
    ax: Any = fig.add_subplot(projection="3d")  # mplot3d ships no type information
    ax.plot(
        pts[:, 0], pts[:, 1], pts[:, 2], "-", color="tab:blue", linewidth=1.8, label="end effector"
    )
    cloud = [pts[np.all(np.isfinite(pts), axis=1)]]
    if arm_waypoints is not None:
        wp = np.asarray(arm_waypoints, dtype=np.float64)
        if wp.ndim != 2 or wp.shape[1] != 3 or wp.shape[0] < 1:
            raise ValueError(f"arm_waypoints must have shape (M, 3), got {wp.shape}")
        ax.plot(wp[:, 0], wp[:, 1], wp[:, 2], ":", color="tab:orange", linewidth=1.2)
        ax.scatter(wp[:, 0], wp[:, 1], wp[:, 2], color="tab:orange", s=18, label="waypoints")
        for i, (wx, wy, wz) in enumerate(wp, start=1):
            ax.text(float(wx), float(wy), float(wz), f" {i}", fontsize=9, color="0.15")
        for k, name, marker, color in (*_WAYPOINT_MARKS, _STORE_MARK):
            if k < wp.shape[0]:
                ax.scatter(
                    [wp[k, 0]],
                    [wp[k, 1]],
                    [wp[k, 2]],
                    marker=marker,
                    color=color,
                    s=90,
                    edgecolors="k",
                    depthshade=False,
                    label=f"{name} ({k + 1})",
                )
        cloud.append(wp[np.all(np.isfinite(wp), axis=1)])
    allpts = np.concatenate(cloud, axis=0)
    if allpts.shape[0]:
        # Equal scale on all three axes.
        lo, hi = allpts.min(axis=0), allpts.max(axis=0)
        centre, half = (lo + hi) / 2.0, max(float(np.max(hi - lo)) / 2.0, 0.05) * 1.05
        ax.set_xlim(centre[0] - half, centre[0] + half)
        ax.set_ylim(centre[1] - half, centre[1] + half)
        ax.set_zlim(centre[2] - half, centre[2] + half)
        ax.set_box_aspect((1.0, 1.0, 1.0))
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.set_zlabel("z [m]")
    ax.set_title("Arm end-effector trajectory (arm-base frame)")
    ax.legend(loc="upper left", fontsize=8)
    return _save(fig, out_dir, "arm_ee_path.png")


def plot_arm_joints(telemetry: Telemetry, out_dir: Path) -> Path:
    """``arm_joints.png``: 2×3 joints q1…q6, desired (dashed) vs actual [deg], arm phase."""
    _require(telemetry, _NEEDS["arm_joints"], "arm_joints")
    n = _n_rows(telemetry)
    fig = _new_figure()
    window = _arm_window(telemetry, n)
    _desired_vs_actual(
        fig, telemetry, JOINTS, (2, 3), "deg", math.degrees(1.0), "Arm joint angles", window
    )
    return _save(fig, out_dir, "arm_joints.png")


def plot_arm_torques(telemetry: Telemetry, out_dir: Path) -> Path:
    """``arm_torques.png``: joint torques [N·m] over the arm phase; the task scheduler's mode
    (``arm_mode``, 0–13) below when present."""
    _require(telemetry, _NEEDS["arm_torques"], "arm_torques")
    n = _n_rows(telemetry)
    start, stop = _arm_window(telemetry, n)
    idx = _indices(start, stop)
    t = _col(telemetry, "t")
    fig = _new_figure()
    has_mode = "arm_mode" in telemetry
    if has_mode:
        ax_tau, ax_mode = fig.subplots(2, 1, sharex=True, gridspec_kw={"height_ratios": (3.0, 1.0)})
        axes = [ax_tau, ax_mode]
    else:
        ax_tau = fig.add_subplot()
        axes = [ax_tau]
    for name, joint in zip(_TAU_ARM, JOINTS, strict=True):
        ax_tau.plot(t[idx], _col(telemetry, name)[idx], linewidth=1.0, label=joint)
    ax_tau.set_ylabel("joint torque [N·m]")
    ax_tau.set_title("Arm joint torques")
    _legend(ax_tau, ncols=6)
    if has_mode:
        ax_mode.step(t[idx], _col(telemetry, "arm_mode")[idx], where="post", color="tab:purple")
        ax_mode.set_ylabel("arm mode")
        ax_mode.set_ylim(-0.5, 13.5)
        ax_mode.set_yticks(range(0, 14, 2))
    _mark_phases(axes, t, _phase_codes(telemetry), start, stop)
    _time_axes(axes)
    return _save(fig, out_dir, "arm_torques.png")


# --------------------------------------------------------------------------- all


def write_all_plots(
    telemetry: Telemetry,
    waypoints: FloatArray,
    out_dir: Path,
    sample_xy: tuple[float, float] | None = None,
    arm_waypoints: FloatArray | None = None,
) -> list[Path]:
    """Write every figure whose columns are present; return the paths written, in order.

    ``t``, ``x`` and ``y`` are required (:class:`KeyError` naming the missing ones); a figure
    lacking any other of its columns is skipped (and logged), so telemetry without arm
    columns gives no arm figures.

    Args:
        telemetry: column name → 1-D float array, one entry per control step.
        waypoints: (N, 2) desired rover path [m].
        out_dir: directory to write into (created if needed).
        sample_xy: the sample's world x, y [m], marked on the path figure when given.
        arm_waypoints: (M, 3) arm task-space waypoints [m] in the arm-base frame.
    """
    _require(telemetry, CORE_COLUMNS, "write_all_plots")
    _n_rows(telemetry)
    out_dir = Path(out_dir)
    written = [plot_path_xy(telemetry, waypoints, out_dir, sample_xy)]
    simple = {
        "steering": plot_steering,
        "wheel_speeds": plot_wheel_speeds,
        "chassis_speed": plot_chassis_speed,
        "attitude": plot_attitude,
        "suspension": plot_suspension,
        "torques": plot_torques,
        "cross_track": plot_cross_track,
        "arm_joints": plot_arm_joints,
        "arm_torques": plot_arm_torques,
    }
    for figure in _NEEDS:
        if figure == "path_xy":
            continue
        if not _has(telemetry, _NEEDS[figure]):
            missing = [c for c in _NEEDS[figure] if c not in telemetry]
            kind = "arm figure" if figure in _ARM_FIGURES else "figure"
            _log.info("skipping %s %s: no column(s) %s", kind, figure, ", ".join(missing))
            continue
        if figure == "arm_ee_path":
            written.append(plot_arm_ee_path(telemetry, out_dir, arm_waypoints))
        else:
            written.append(simple[figure](telemetry, out_dir))
    return written
