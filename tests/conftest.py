"""Shared fixtures: synthetic terrains and a helper that drives a whole headless mission."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
import pytest
from numpy.typing import NDArray

from server.report.metrics import drive_metrics
from server.runner import HeadlessResult, run_headless
from server.scenario import Scenario, load_scenario
from server.sim.terrain import HeightGrid
from server.twin import Twin


def plane_grid(
    slope_deg: float = 0.0,
    bumps_m: float = 0.0,
    extent: tuple[float, float, float, float] = (-10.0, -15.0, 30.0, 15.0),
    spacing: float = 0.25,
    seed: int = 7,
) -> HeightGrid:
    """A tilted plane (rising along +x by ``slope_deg``) with optional smooth bumps [m]."""
    x0, y0, x1, y1 = extent
    xs = np.arange(x0, x1 + 1e-9, spacing)
    ys = np.arange(y0, y1 + 1e-9, spacing)
    gx, gy = np.meshgrid(xs, ys)
    z = math.tan(math.radians(slope_deg)) * gx
    if bumps_m > 0:
        rng = np.random.default_rng(seed)
        for _ in range(6):
            kx, ky = rng.uniform(0.5, 2.5, size=2)
            ph = rng.uniform(0, 2 * math.pi)
            z = z + bumps_m / 6 * np.sin(kx * gx + ph) * np.cos(ky * gy + ph)
    return HeightGrid.from_axes(xs, ys, z)


@dataclass(frozen=True)
class MissionRun:
    """A finished headless mission and its metrics."""

    twin: Twin
    result: HeadlessResult
    metrics: dict[str, Any]

    @property
    def columns(self) -> dict[str, NDArray[np.float64]]:
        return self.twin.log.columns()


def drive_mission(
    scenario: Scenario,
    waypoints: NDArray[np.float64] | None = None,
    grid: HeightGrid | None = None,
) -> MissionRun:
    """Run a mission to its end and compute its metrics."""
    twin = Twin(scenario, waypoints, grid)
    result = run_headless(twin)
    metrics = drive_metrics(
        twin.log.columns(),
        twin.path,
        goal_radius_m=scenario.drive.goal_radius_m,
        wall_time_s=result.wall_time_s,
        final_mode=result.mode.value,
    )
    return MissionRun(twin, result, metrics)


@pytest.fixture(scope="session")
def path1_scenario() -> Scenario:
    return load_scenario("path1")
