"""The stored-run events the simulation thread sends, and the mission tracker behind them.

See ``server.session.twin_session`` for the threading: these objects are made on the
simulation thread and consumed by the run writer (``server.session.run_writer``).
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from server.report.mission_facts import MissionFacts
from server.twin.mission_modes import Mode
from server.twin.snapshot import Snapshot
from server.twin.twin import Twin

ACTIVE_MODES = (Mode.DRIVING, Mode.PAUSED, Mode.ARM)


@dataclass(frozen=True)
class MissionRecord(MissionFacts):
    """The current mission's telemetry and facts, copied on the simulation thread."""

    started: bool
    """A mission was started since the last reset (else ``columns`` is the whole log)."""
    first_row_utc_s: float
    """When the first row of ``columns`` was recorded [s since the Unix epoch, UTC]: the
    mission's start, or (before any start) the log's first step after the reset."""


@dataclass(eq=False)
class RunHandle:
    """One mission being stored: made on the simulation thread, its id set by the writer."""

    scenario: str
    run_id: int | None = None
    broken: bool = False
    """The run could not be started in the store: its later events are dropped."""


@dataclass(frozen=True)
class RunStarted:
    """A mission started: store a new run."""

    handle: RunHandle
    meta: dict[str, object]


@dataclass(frozen=True)
class RunRows:
    """The mission's next telemetry rows (shape (k, len(MISSION_COLUMNS)), a private copy)."""

    handle: RunHandle
    rows: NDArray[np.float64]
    frames: NDArray[np.float64] | None = None
    """The replay frames of the same steps, ``[t_sim, qpos...]`` per step (a private copy;
    ``server.store.replay_frames``)."""


@dataclass(frozen=True)
class RunEnded:
    """The mission ended with ``status``; its metrics come from ``record``."""

    handle: RunHandle
    status: str
    record: MissionRecord
    goal_radius_m: float
    meta_update: dict[str, object] | None = None
    """What the run's description (``RunStarted.meta``) says differently at its end: the path
    and its origin when a new path was set during the run (``run_recorder.path_meta``)."""


@dataclass(frozen=True)
class RunLogged:
    """The mission's next event-log entries (``LoggedEvent.body()`` dicts, oldest first)."""

    handle: RunHandle
    events: tuple[dict[str, object], ...]


RunEvent = RunStarted | RunRows | RunLogged | RunEnded
RunSink = Callable[[RunEvent], None]
"""Where the simulation thread sends run events; it must not block (a queue's put)."""

END_STATUS = {Mode.DONE: "done", Mode.FAILED: "failed"}
"""The stored status of a mission that ended in this mode (any other end: "stopped")."""


class MissionTracker:
    """Where the current mission is in ``Twin.log``, and its wall time (sim thread only).

    A mission runs from the step that made the mode active (driving, paused, arm) to the
    step that ended it (done, failed, or idle after a stop) included, as a headless run's log.
    """

    def __init__(self) -> None:
        self.start_row: int | None = None
        self.end_row: int | None = None
        self.wall_start = 0.0
        self.wall_end: float | None = None
        self.start_utc_s = time.time()
        """UTC [s] of the mission's first row."""
        self.log_utc_s = time.time()
        """UTC [s] of the log's first row (its first step after a reset)."""
        self.missions = 0
        """Missions started so far (tells one mission from the next)."""
        self.start_t: float | None = None
        """Sim time [s] of the mission's first row (None before any start since a reset):
        the zero of mission elapsed time."""
        self.end_t: float | None = None
        """Sim time [s] of the step that ended the mission (None while it runs): mission
        elapsed time stops there."""
        self._mode = Mode.IDLE
        self._rows = 0
        self._t = -1.0

    def observe(self, twin: Twin, snap: Snapshot) -> None:
        rows = len(twin.log)
        if rows < self._rows or snap.t < self._t:  # ResetMission cleared the log
            self.start_row = None
            self.start_t = None
            self.end_t = None
            self.log_utc_s = time.time()
        was_active = self._mode in ACTIVE_MODES
        active = snap.mode in ACTIVE_MODES
        if active and not was_active:
            self.start_row, self.end_row = max(rows - 1, 0), None
            self.start_t = (
                float(twin.log.rows[self.start_row, twin.layout.index["t"]]) if rows else snap.t
            )
            self.wall_start = time.monotonic()
            self.start_utc_s = time.time()
            self.wall_end = None
            self.end_t = None
            self.missions += 1
        elif was_active and not active:
            self.end_row = rows
            self.wall_end = time.monotonic()
            self.end_t = snap.t
        self._mode, self._rows, self._t = snap.mode, rows, snap.t

    def mission_time_s(self, t: float) -> float:
        """Mission elapsed time [s] at sim time ``t``: min(``t``, the mission's end) − its
        start (the clock of ``metrics.sim_time_s``), so a finished mission shows its length
        and the clock stands still until the next start; 0 before any start since the last
        reset."""
        start = self.start_t
        if start is None:
            return 0.0
        end = self.end_t
        return max((t if end is None else min(t, end)) - start, 0.0)

    def wall_time_s(self) -> float:
        if self.start_row is None:
            return 0.0
        end = self.wall_end if self.wall_end is not None else time.monotonic()
        return end - self.wall_start
