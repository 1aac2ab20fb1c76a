"""The headless-speed benchmark's measuring: the physics alone steps every period the loop ran."""

from __future__ import annotations

import dataclasses
import time

from bench.headless_speed import CHUNK_PERIODS, interleaved_run
from server.config.scenario_loader import load_scenario


def test_the_physics_alone_steps_every_period_of_the_loop_in_turns() -> None:
    scenario = dataclasses.replace(load_scenario("path1"), sample_xy=None)
    turns = interleaved_run(scenario, time.process_time)
    dt = scenario.physics.control_period_s
    assert turns.periods > 10 * CHUNK_PERIODS  # a whole drive, many turns
    assert turns.periods % CHUNK_PERIODS != 0  # the last turn is a partial one
    assert turns.alone_periods == turns.periods
    assert abs(turns.periods * dt - turns.sim_s) < 1e-6  # one row a period of the mission
    assert turns.loop_s > 0.0
    assert turns.alone_s > 0.0
