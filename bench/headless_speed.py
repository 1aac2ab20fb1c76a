"""Headless speed: real-time factor of the missions and the control loop's overhead.

For each case (the path-1 and path-2 drives alone, and the whole path-1 mission with the
arm phase), runs the full twin loop (sense → control → gate → setpoints → record → physics),
and beside it replays the recorded controls (the motor drives' setpoints, one row a control
period) through the physics alone (``RoverSim.advance``: one ``mj_step`` call per period
with the model's contact-set refresh; the joint loops run inside it) from the same settled
start. The two take turns every second of sim time (``CHUNK_PERIODS``), so a shared host's
slow spells weigh on both alike; best of ``--repeats`` each, printed as ratios measured in
this one run. The replay does not switch the grasp welds, so its arm phase is physics of the
same cost, not the same motion.

    python -m bench.headless_speed [--repeats 3] [--quick] [--clock wall|cpu] [--json PATH]

``--quick`` runs each case once; ``--clock cpu`` times with the process's CPU time instead
of the wall clock (on a shared machine it counts only this process's own work; the figures
keep their names); ``--json PATH`` also writes the figures as one flat JSON object
(``<case>_rtf_ratio``, ``<case>_loop_over_physics_ratio``, ``<case>_sim_s`` …).
"""

from __future__ import annotations

import argparse
import dataclasses
import time
from collections.abc import Callable
from pathlib import Path
from typing import NamedTuple

import numpy as np
from numpy.typing import NDArray

from bench.results import write_json
from server.config.scenario import Scenario
from server.config.scenario_loader import load_scenario
from server.session.runner import run_headless
from server.twin.twin import Twin

CLOCKS: dict[str, Callable[[], float]] = {"wall": time.perf_counter, "cpu": time.process_time}
"""The clocks a run can be timed with [s]: the wall clock, or this process's CPU time."""


CHUNK_PERIODS = 25
"""Control periods of the full loop between two turns of the physics alone (1 s of sim
time at 25 Hz): each turn lasts tens of milliseconds, so each keeps its own MjData in cache
through its turn, and a shared host's slow spells (which last seconds) fall on both alike."""


class PhysicsAlone:
    """The same model stepped with the loop's recorded controls (one row a period) through
    ``RoverSim.advance`` alone, from the same settled start, timed in turns."""

    def __init__(self, scenario: Scenario, clock: Callable[[], float]) -> None:
        self.sim = Twin(scenario).sim
        self.clock = clock
        self.pending: list[NDArray[np.float64]] = []
        self.seconds = 0.0
        """Time [s] spent stepping so far."""
        self.periods = 0
        """Control periods stepped so far."""

    def run_pending(self) -> None:
        """Step the rows recorded since the last turn."""
        sim, ctrl = self.sim, self.sim.data.ctrl
        t0 = self.clock()
        for row in self.pending:
            ctrl[:] = row
            sim.advance()
        self.seconds += self.clock() - t0
        self.periods += len(self.pending)
        self.pending.clear()


class Turns(NamedTuple):
    """What one interleaved run measured."""

    loop_s: float
    """The full loop's time [s]."""
    alone_s: float
    """The physics' alone [s]."""
    sim_s: float
    """The simulated time of the mission [s]."""
    periods: int
    """Control periods the loop ran."""
    alone_periods: int
    """Control periods the physics alone stepped (the same, once the run is over)."""


def interleaved_run(scenario: Scenario, clock: Callable[[], float] = time.perf_counter) -> Turns:
    """One headless mission and the physics alone, alternating every ``CHUNK_PERIODS``.

    The loop's time is the run's minus what the benchmark does in its ``on_step`` (the
    copy of each period's controls and the physics' turns)."""
    twin = Twin(scenario)
    alone = PhysicsAlone(scenario, clock)
    outside = [0.0]
    periods = [0]

    def on_step(t: Twin) -> None:
        t0 = clock()
        periods[0] += 1
        alone.pending.append(t.sim.data.ctrl.copy())
        if len(alone.pending) >= CHUNK_PERIODS:
            alone.run_pending()
        outside[0] += clock() - t0

    t0 = clock()
    result = run_headless(twin, on_step=on_step)
    loop_s = clock() - t0 - outside[0]
    alone.run_pending()
    return Turns(loop_s, alone.seconds, result.sim_time_s, periods[0], alone.periods)


def measure(
    scenario: Scenario, repeats: int, clock: Callable[[], float] = time.perf_counter
) -> dict[str, float]:
    """Full-loop and physics-only figures of one headless mission (best of ``repeats``)."""
    full, bare = [], []
    sim_s = 0.0
    for _ in range(repeats):
        turns = interleaved_run(scenario, clock)
        full.append(turns.loop_s)
        bare.append(turns.alone_s)
        sim_s = turns.sim_s
    return {
        "sim_s": sim_s,
        "wall_s": min(full),
        "rtf": sim_s / min(full),
        "bare_wall_s": min(bare),
        "ratio": min(full) / min(bare),
    }


def cases() -> dict[str, Scenario]:
    """The benchmark cases: both drives alone, and the whole path-1 mission."""
    p1, p2 = load_scenario("path1"), load_scenario("path2")
    return {
        "path1 drive": dataclasses.replace(p1, sample_xy=None),
        "path2 drive": dataclasses.replace(p2, sample_xy=None),
        "path1 mission": p1,
    }


def json_key(case: str) -> str:
    """``path1 drive`` → ``path1_drive``."""
    return case.replace(" ", "_")


def main(argv: list[str] | None = None) -> None:
    """Print the table (and write the JSON)."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=3, help="runs per figure (best kept)")
    parser.add_argument("--quick", action="store_true", help="one run per figure")
    parser.add_argument(
        "--clock", choices=sorted(CLOCKS), default="wall", help="wall clock or process CPU time"
    )
    parser.add_argument("--json", type=Path, help="also write the figures to this JSON file")
    args = parser.parse_args(argv)
    repeats = 1 if args.quick else args.repeats
    if repeats < 1:
        parser.error("--repeats must be >= 1")
    figures: dict[str, float] = {"repeats_count": repeats}
    print(f"clock: {args.clock}")
    print(
        f"{'case':<15}{'sim [s]':>9}{'wall [s]':>10}{'RTF':>8}{'physics-only [s]':>18}"
        f"{'loop / physics':>16}"
    )
    for name, scenario in cases().items():
        m = measure(scenario, repeats, CLOCKS[args.clock])
        key = json_key(name)
        figures[f"{key}_sim_s"] = m["sim_s"]
        figures[f"{key}_wall_s"] = m["wall_s"]
        figures[f"{key}_rtf_ratio"] = m["rtf"]
        figures[f"{key}_physics_only_wall_s"] = m["bare_wall_s"]
        figures[f"{key}_loop_over_physics_ratio"] = m["ratio"]
        print(
            f"{name:<15}{m['sim_s']:>9.1f}{m['wall_s']:>10.2f}{m['rtf']:>8.1f}"
            f"{m['bare_wall_s']:>18.2f}{m['ratio']:>16.3f}"
        )
    print("targets: RTF >= 20 (path 1 drive), >= 15 (whole mission); loop / physics <= 1.10")
    if args.json:
        write_json(args.json, figures)


if __name__ == "__main__":
    main()
