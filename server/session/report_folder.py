"""A headless run's report folder: telemetry.csv, metrics.json, desired_path.csv and plots."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np

from server.path_files import dump_path_csv
from server.report.mission_facts import MissionFacts, mission_metrics
from server.report.plots import write_all_plots
from server.session.runner import HeadlessResult
from server.twin.telemetry import write_csv
from server.twin.twin import Twin


def task_waypoints(twin: Twin) -> np.ndarray | None:
    """The arm's task-space waypoint positions (7, 3) [m] in the arm-base frame, if planned."""
    plan = twin.arm.plan
    return None if plan is None else np.array([p.pos for p in plan.task], dtype=np.float64)


def run_metrics(twin: Twin, result: HeadlessResult) -> dict[str, Any]:
    """The metrics of a finished headless run (the same computation as a served mission's)."""
    plan, scheduler = twin.arm.plan, twin.arm.scheduler
    facts = MissionFacts(
        columns=twin.log.columns(),
        mode=result.mode,
        wall_time_s=result.wall_time_s,
        path=twin.path,
        drive_arrived=twin.drive_arrived,
        task_waypoints=task_waypoints(twin),
        mode_times=scheduler.mode_times if scheduler else {},
        ik_times_s=tuple(plan.ik_times_s) if plan else (),
        sample_stored=twin.sample_stored(),
        sample_wanted=twin.sample_xy is not None and not twin.scenario.mission.drive_only,
        speed_set_mps=twin.snapshot.speed_set_mps,
        warnings=twin.warnings,
        failure_reason=twin.failure_reason or result.stop_reason,
        stall_torques=tuple(float(v) for v in twin.sim.drives.motors.stall),
        weight_n=twin.sim.weight_n,
    )
    metrics = mission_metrics(facts, twin.scenario.drive.goal_radius_m)
    metrics["scenario"] = twin.scenario.name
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
