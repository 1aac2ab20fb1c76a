"""Running the twin: the only code that reads the wall clock (``time.perf_counter``).

``run_headless`` steps as fast as the machine allows; ``RealTimeRunner`` paces the same
``Twin.step`` against the wall clock on its own thread, for the server.
"""

from __future__ import annotations

import math
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass

from server.twin.commands import StartMission
from server.twin.mission_modes import Mode
from server.twin.twin import Twin

FINAL_MODES = (Mode.DONE, Mode.FAILED)

MAX_STALL_S = 5.0
"""Longest injected stall of the loop [s, wall clock] (``RealTimeRunner.stall``)."""


@dataclass(frozen=True)
class HeadlessResult:
    """How a headless run ended."""

    mode: Mode
    sim_time_s: float
    wall_time_s: float
    steps: int
    limit_s: float = math.inf
    """The run's limit of simulated time [s] (``run_headless``'s ``max_sim_time_s``)."""

    @property
    def stop_reason(self) -> str | None:
        """Why the run ended before its mission did (its limit passed), else None."""
        if self.mode in FINAL_MODES:
            return None
        return (
            f"the run's limit of {self.limit_s:.0f} s of simulated time passed with the mission"
            f" still {self.mode.value}"
        )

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
    return HeadlessResult(twin.mode, twin.sim.time - t_start, wall, steps, limit)


class RealTimeRunner:
    """Steps the twin on its own thread, paced to the wall clock (``time_scale`` × real time).

    The loop keeps an absolute schedule (step k is due at start + k·dt / time_scale), so
    small sleeps' errors do not add up; a loop that falls more than ``max_lag_s`` behind
    (a slow machine, a debugger) drops the backlog instead of racing to catch up, and counts
    it in ``overruns``. ``real_time_factor`` is measured over the last ``window`` steps.
    """

    def __init__(
        self,
        twin: Twin,
        *,
        time_scale: float = 1.0,
        on_step: Callable[[Twin], None] | None = None,
        max_lag_s: float = 0.5,
        window: int = 50,
    ) -> None:
        if not (time_scale > 0 and time_scale < float("inf")):
            raise ValueError(f"time_scale must be finite and > 0, got {time_scale}")
        self.twin = twin
        self.time_scale = time_scale
        self.on_step = on_step
        self.max_lag_s = max_lag_s
        self.overruns = 0
        self.steps = 0
        self._window = window
        self._marks: list[tuple[float, float]] = []
        self._stop = threading.Event()
        self._thread: threading.Thread | None = None
        self._last_step_wall = time.perf_counter()
        self._start_wall = self._last_step_wall
        self.step_lag_s = 0.0
        """How far the latest step ended behind its schedule [s] (0 when on time)."""
        self.error: BaseException | None = None
        self._stall_s = 0.0
        twin.fault_injector.stall = self.stall

    def stall(self, duration_s: float) -> None:
        """Block the loop for ``duration_s`` [s, wall clock, at most MAX_STALL_S] after the
        current step: the injected ``block_loop`` fault (tests of the watchdogs)."""
        self._stall_s = min(max(duration_s, 0.0), MAX_STALL_S)

    def start(self) -> None:
        """Start the loop thread (once)."""
        if self._thread is not None:
            raise RuntimeError("the runner is already started")
        self._thread = threading.Thread(target=self._run, name="twin-sim", daemon=True)
        self._thread.start()

    def stop(self, timeout_s: float = 5.0) -> None:
        """Ask the loop to stop after its current step and wait for it."""
        self._stop.set()
        if self._thread is not None:
            self._thread.join(timeout_s)

    @property
    def running(self) -> bool:
        """The loop thread is alive."""
        return self._thread is not None and self._thread.is_alive()

    @property
    def seconds_since_step(self) -> float:
        """Wall-clock time since the last completed step [s] (a stall shows here)."""
        return time.perf_counter() - self._last_step_wall

    @property
    def loop_time_s(self) -> float:
        """Wall time from the loop's start to its latest step [s] (with ``steps``, and the
        snapshot's time taken at that same step, a client measures the pace over any span)."""
        return self._last_step_wall - self._start_wall

    @property
    def real_time_factor(self) -> float:
        """Simulated seconds per wall second over the recent window (0 before two steps)."""
        marks = self._marks
        if len(marks) < 2:
            return 0.0
        (w0, s0), (w1, s1) = marks[0], marks[-1]
        return (s1 - s0) / (w1 - w0) if w1 > w0 else 0.0

    @property
    def pace(self) -> float:
        """The loop's recent speed as a fraction of the one asked for (1.0: on time).

        Simulated time over the window of recent steps, divided by the wall time from the
        window's first step to now (so a loop that stopped stepping loses pace at once), and
        by ``time_scale``; 1.0 before two steps."""
        marks = self._marks
        if len(marks) < 2:
            return 1.0
        (w0, s0), (_, s1) = marks[0], marks[-1]
        wall = time.perf_counter() - w0
        return (s1 - s0) / wall / self.time_scale if wall > 0 else 1.0

    def _run(self) -> None:
        dt_wall = self.twin.dt / self.time_scale
        due = self._start_wall = time.perf_counter()
        try:
            while not self._stop.is_set():
                self.twin.step()
                self.steps += 1
                if self.on_step is not None:
                    self.on_step(self.twin)
                if self._stall_s > 0.0:  # an injected stall, after its ticket was answered
                    stall, self._stall_s = self._stall_s, 0.0
                    self._stop.wait(stall)
                now = time.perf_counter()
                self._last_step_wall = now
                # Simulated time as steps × dt, not the twin's clock: a reset sets that back.
                self._marks.append((now, self.steps * self.twin.dt))
                if len(self._marks) > self._window:
                    del self._marks[0]
                due += dt_wall
                lag = now - due
                self.step_lag_s = max(lag, 0.0)
                if lag > self.max_lag_s:
                    self.overruns += 1
                    due = now
                elif lag < 0:
                    self._stop.wait(-lag)
        except BaseException as err:  # the server reports it; the thread must not vanish
            self.error = err
            raise
