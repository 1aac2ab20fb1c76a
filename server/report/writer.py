"""Writing a run's report folder: telemetry.csv, metrics.json, desired_path.csv and plots."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np

from server.path_files import dump_path_csv
from server.report.arm_metrics import arm_metrics
from server.report.metrics import drive_metrics
from server.report.plots import write_all_plots
from server.runner import HeadlessResult
from server.telemetry import write_csv
from server.twin import Twin


def task_waypoints(twin: Twin) -> np.ndarray | None:
    """The arm's task-space waypoint positions (7, 3) [m] in the arm-base frame, if planned."""
    plan = twin.arm.plan
    return None if plan is None else np.array([p.pos for p in plan.task], dtype=np.float64)


def run_metrics(twin: Twin, result: HeadlessResult) -> dict[str, Any]:
    """The metrics of a finished run (telemetry-derived figures plus the run's own facts)."""
    columns = twin.log.columns()
    metrics = drive_metrics(
        columns,
        twin.path,
        goal_radius_m=twin.scenario.drive.goal_radius_m,
        wall_time_s=result.wall_time_s,
        final_mode=result.mode.value,
        arrived=twin.drive_arrived,
    )
    plan = twin.arm.plan
    scheduler = twin.arm.scheduler
    metrics.update(
        arm_metrics(
            columns,
            task_waypoints(twin),
            scheduler.mode_times if scheduler else {},
            plan.ik_times_s if plan else (),
            twin.sample_stored(),
        )
    )
    metrics["mission_time_s"] = metrics["sim_time_s"]
    wanted_sample = twin.sample_xy is not None
    metrics["mission_success"] = bool(
        result.mode.value == "done"
        and metrics["reached_goal"]
        and (metrics["sample_stored"] or not wanted_sample)
    )
    metrics["scenario"] = twin.scenario.name
    metrics["speed_set_mps"] = twin.snapshot.speed_set_mps
    metrics["mujoco_warnings"] = twin.warnings
    metrics["failure_reason"] = twin.failure_reason
    return metrics


def write_report(
    out_dir: Path,
    twin: Twin,
    result: HeadlessResult,
    *,
    plots: bool = True,
    sample_xy: tuple[float, float] | None = None,
) -> dict[str, Any]:
    """Write the report of a finished run into ``out_dir`` (created); returns the metrics."""
    out_dir.mkdir(parents=True, exist_ok=True)
    columns = twin.log.columns()
    metrics = run_metrics(twin, result)
    write_csv(columns, out_dir / "telemetry.csv")
    dump_path_csv(twin.path, out_dir / "desired_path.csv")
    (out_dir / "metrics.json").write_text(
        json.dumps(metrics, indent=2, allow_nan=False) + "\n", encoding="utf-8"
    )
    if plots:
        wps = task_waypoints(twin)
        write_all_plots(
            columns,
            twin.path,
            out_dir,
            sample_xy=sample_xy or twin.sample_xy,
            arm_waypoints=None if wps is None else wps[:6],
        )
    return metrics
