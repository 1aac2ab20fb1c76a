"""The metrics' cross-track error, signed for the figures (``signed_path_error``)."""

from __future__ import annotations

import numpy as np
import pytest

from server.config.scenario import Scenario
from server.report.metrics import signed_path_error
from server.twin.mission_modes import Mode
from server.twin.telemetry import PHASE_OF_MODE
from tests.conftest import drive_mission

PATH = np.array([[0.0, 0.0], [10.0, 0.0]])


def test_the_sign_is_the_controllers_and_the_overshoot_counts() -> None:
    x = np.array([5.0, 5.0, 10.4, -0.3])
    y = np.array([0.2, -0.3, 0.3, 0.4])
    side = np.array([0.2, -0.3, 0.3, 0.4])  # the controller's lateral offsets
    np.testing.assert_allclose(signed_path_error(x, y, side, PATH), [0.2, -0.3, 0.5, 0.5])


def test_along_the_path_it_is_the_telemetrys_cross_track(
    drive_only_scenario: Scenario,
) -> None:
    run = drive_mission(drive_only_scenario)
    c = run.columns
    driving = c["phase"] == PHASE_OF_MODE[Mode.DRIVING]
    along = driving & (c["remaining"] > 0.1)
    error = signed_path_error(c["x"], c["y"], c["cross_track"], run.twin.path)
    np.testing.assert_allclose(error[along], c["cross_track"][along], atol=1e-9)
    rms = float(np.sqrt(np.mean(error[driving] ** 2)))
    assert rms == pytest.approx(run.metrics["cross_track_rms_m"], rel=1e-12)
    assert float(np.abs(error[driving]).max()) == pytest.approx(
        run.metrics["cross_track_max_m"], rel=1e-12
    )
