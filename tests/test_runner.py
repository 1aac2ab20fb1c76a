"""The real-time runner: paced stepping on its own thread, commands answered across threads."""

from __future__ import annotations

import time

import numpy as np
import pytest

from server.config.scenario import Scenario
from server.session.report_folder import run_metrics
from server.session.runner import RealTimeRunner, run_headless
from server.twin import commands as cmd
from server.twin.command_ticket import ACCEPTED
from server.twin.mission_modes import Mode
from server.twin.twin import Twin
from tests.conftest import plane_grid

PATH = np.array([[0.0, 0.0], [10.0, 0.0]])


@pytest.fixture
def twin(drive_only_scenario: Scenario) -> Twin:
    return Twin(drive_only_scenario, PATH, plane_grid())


@pytest.mark.parametrize("scale", [1.0, 4.0])
def test_never_runs_ahead_of_the_scaled_clock(twin: Twin, scale: float) -> None:
    runner = RealTimeRunner(twin, time_scale=scale)
    t0 = time.perf_counter()
    runner.start()
    time.sleep(0.6)
    runner.stop()
    elapsed = time.perf_counter() - t0
    assert not runner.running
    assert runner.steps > 0
    assert twin.sim.time <= scale * elapsed + 2 * twin.dt


def test_commands_from_another_thread_get_answers(twin: Twin) -> None:
    runner = RealTimeRunner(twin, time_scale=8.0)
    runner.start()
    try:
        result = twin.submit(cmd.PauseMission()).wait(5.0)
        assert result is not None and not result.accepted and result.code == "not_driving"
        result = twin.submit(cmd.StartMission()).wait(5.0)
        assert result is not None and result.accepted
        result = twin.submit(cmd.StartMission()).wait(5.0)
        assert result is not None and result.code == "mission_active"
        deadline = time.perf_counter() + 10.0
        while twin.snapshot["v"] < 0.1 and time.perf_counter() < deadline:
            time.sleep(0.05)
        result = twin.submit(cmd.StartPickup()).wait(5.0)
        assert result is not None and result.code == "rover_moving"
        assert twin.submit(cmd.PauseMission()).wait(5.0) == ACCEPTED
    finally:
        runner.stop()
    assert runner.error is None


def test_bad_time_scale(twin: Twin) -> None:
    for bad in (0.0, -1.0, float("nan"), float("inf")):
        with pytest.raises(ValueError, match="time_scale"):
            RealTimeRunner(twin, time_scale=bad)


def test_no_sample_means_no_pickup(twin: Twin) -> None:
    ticket = twin.submit(cmd.StartPickup())
    twin.step()
    result = ticket.result
    assert result is not None and result.code == "no_sample"


def test_the_real_time_factor_stays_positive_across_a_reset(twin: Twin) -> None:
    """The twin's clock goes back to zero at a reset; the runner's factor must not."""
    runner = RealTimeRunner(twin, time_scale=4.0, window=10)
    runner.start()
    try:
        assert twin.submit(cmd.StartMission()).wait(5.0) == ACCEPTED
        deadline = time.perf_counter() + 5.0
        while twin.sim.time < 4.0 and time.perf_counter() < deadline:
            time.sleep(0.02)
        t_before = twin.sim.time
        assert twin.submit(cmd.ResetMission()).wait(5.0) == ACCEPTED
        factors = []
        for _ in range(10):
            time.sleep(0.03)
            factors.append(runner.real_time_factor)
        assert twin.sim.time < t_before  # the clock did go back
        assert min(factors) > 0.0
    finally:
        runner.stop()


def test_a_headless_run_cut_short_by_its_limit_says_so(twin: Twin) -> None:
    result = run_headless(twin, max_sim_time_s=2.0)
    assert result.mode is Mode.DRIVING
    assert result.stop_reason == (
        "the run's limit of 2 s of simulated time passed with the mission still driving"
    )
    metrics = run_metrics(twin, result)
    assert metrics["failure_reason"] == result.stop_reason
    assert metrics["mission_success"] is False


def test_a_headless_run_that_ends_its_mission_has_no_stop_reason(twin: Twin) -> None:
    result = run_headless(twin)
    assert result.mode is Mode.DONE
    assert result.stop_reason is None
    assert run_metrics(twin, result)["failure_reason"] is None
