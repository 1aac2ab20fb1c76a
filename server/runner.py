"""Running the twin: the only code that reads the wall clock (``time.perf_counter``).

``run_headless`` steps as fast as the machine allows; the real-time runner for the server
paces the same ``Twin.step`` against the wall clock.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass

from server.commands import StartMission
from server.mission_modes import Mode
from server.twin import Twin

FINAL_MODES = (Mode.DONE, Mode.FAILED)


@dataclass(frozen=True)
class HeadlessResult:
    """How a headless run ended."""

    mode: Mode
    sim_time_s: float
    wall_time_s: float
    steps: int

    @property
    def real_time_factor(self) -> float:
        """Simulated seconds per wall-clock second."""
        return self.sim_time_s / self.wall_time_s if self.wall_time_s > 0 else float("inf")


def run_headless(
    twin: Twin,
    *,
    max_sim_time_s: float | None = None,
    on_progress: Callable[[float], None] | None = None,
    progress_every_s: float = 1.0,
    on_step: Callable[[Twin], None] | None = None,
) -> HeadlessResult:
    """Start the mission and step until it is done or failed, or ``max_sim_time_s`` passes.

    ``on_progress(t)`` is called about every ``progress_every_s`` of simulated time;
    ``on_step(twin)`` after every step (on this thread, so it may read the twin's state).
    """
    limit = max_sim_time_s if max_sim_time_s is not None else twin.mission_timeout_s() + 5.0
    twin.submit(StartMission())
    t_start = twin.sim.time
    next_report = t_start + progress_every_s
    steps = 0
    wall0 = time.perf_counter()
    while True:
        twin.step()
        steps += 1
        if on_step is not None:
            on_step(twin)
        t = twin.sim.time
        if on_progress is not None and t >= next_report:
            on_progress(t - t_start)
            next_report += progress_every_s
        if twin.mode in FINAL_MODES or t - t_start >= limit:
            break
    wall = time.perf_counter() - wall0
    return HeadlessResult(twin.mode, twin.sim.time - t_start, wall, steps)
