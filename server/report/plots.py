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
from pathlib import Path

from server.report.arm_figures import plot_arm_ee_path, plot_arm_joints, plot_arm_torques
from server.report.figure_style import MAX_POINTS
from server.report.plant_figures import plot_power_energy, plot_slip, plot_wheel_loads
from server.report.rover_figures import (
    plot_attitude,
    plot_chassis_speed,
    plot_cross_track,
    plot_path_xy,
    plot_steering,
    plot_suspension,
    plot_torques,
    plot_wheel_speeds,
)
from server.report.telemetry_columns import (
    ARM_COLUMNS,
    ARM_FIGURES,
    CORE_COLUMNS,
    NEEDS,
    PHASE_NAMES,
    FloatArray,
    Telemetry,
    has_columns,
    n_rows,
    require_columns,
)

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
    require_columns(telemetry, CORE_COLUMNS, "write_all_plots")
    n_rows(telemetry)
    out_dir = Path(out_dir)
    written = [plot_path_xy(telemetry, waypoints, out_dir, sample_xy)]
    simple = {
        "steering": plot_steering,
        "wheel_speeds": plot_wheel_speeds,
        "chassis_speed": plot_chassis_speed,
        "attitude": plot_attitude,
        "suspension": plot_suspension,
        "torques": plot_torques,
        "arm_joints": plot_arm_joints,
        "arm_torques": plot_arm_torques,
        "slip": plot_slip,
        "wheel_loads": plot_wheel_loads,
        "power_energy": plot_power_energy,
    }
    for figure in NEEDS:
        if figure == "path_xy":
            continue
        if not has_columns(telemetry, NEEDS[figure]):
            missing = [c for c in NEEDS[figure] if c not in telemetry]
            kind = "arm figure" if figure in ARM_FIGURES else "figure"
            _log.info("skipping %s %s: no column(s) %s", kind, figure, ", ".join(missing))
            continue
        if figure == "arm_ee_path":
            written.append(plot_arm_ee_path(telemetry, out_dir, arm_waypoints))
        elif figure == "cross_track":
            written.append(plot_cross_track(telemetry, out_dir, waypoints))
        else:
            written.append(simple[figure](telemetry, out_dir))
    return written
