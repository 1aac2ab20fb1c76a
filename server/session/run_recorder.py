"""Each mission as a stored run: the simulation thread's side of run recording.

After every step the session calls ``RunRecorder.observe``. About once a second
(``RUN_FLUSH_S``) it copies the mission's log rows since the last batch (one slice of
``Twin.log``), with the replay frames of the same steps (MuJoCo's ``qpos`` after each,
``server.session.replay_capture``), and hands them to the sink; at the mission's end, the
rest and a ``MissionRecord``. The sink only queues: SQLite and the metrics are done on the run
writer's thread (``server.session.run_writer``), never on the simulation thread.
"""

from __future__ import annotations

import time

import numpy as np
from numpy.typing import NDArray

from server.config.scenario import Scenario
from server.session.event_log import EventLog, LoggedEvent
from server.session.replay_capture import ReplayCapture
from server.session.run_events import (
    END_STATUS,
    MissionRecord,
    MissionTracker,
    RunEnded,
    RunHandle,
    RunLogged,
    RunRows,
    RunSink,
    RunStarted,
)
from server.sim.replay_kinematics import qpos_layout
from server.twin.telemetry import MISSION_COLUMNS
from server.twin.twin import Twin

RUN_FLUSH_S = 1.0
"""How often the simulation thread hands a running mission's new rows to the run writer [s]."""


def mission_record(twin: Twin, mission: MissionTracker) -> MissionRecord:
    """The current mission's telemetry and facts, copied (call on the simulation thread)."""
    start = mission.start_row
    started = start is not None and start < len(twin.log)
    columns = twin.log.columns()
    if started:
        assert start is not None
        end = mission.end_row
        columns = {name: values[start:end] for name, values in columns.items()}
    plan = twin.arm.plan
    scheduler = twin.arm.scheduler
    return MissionRecord(
        columns=columns,
        started=started,
        first_row_utc_s=mission.start_utc_s if started else mission.log_utc_s,
        mode=twin.mode,
        wall_time_s=mission.wall_time_s(),
        path=twin.path.copy(),
        drive_arrived=twin.drive_arrived,
        task_waypoints=None
        if plan is None
        else np.array([p.pos for p in plan.task], dtype=np.float64),
        mode_times=scheduler.mode_times if scheduler is not None else {},
        ik_times_s=tuple(plan.ik_times_s) if plan is not None else (),
        sample_stored=twin.sample_stored(),
        sample_wanted=twin.sample_xy is not None,
        speed_set_mps=twin.snapshot.speed_set_mps,
        warnings=twin.warnings,
        failure_reason=twin.failure_reason,
        stall_torques=tuple(float(v) for v in twin.sim.drives.motors.stall),
        weight_n=twin.sim.weight_n,
    )


def _origin(twin: Twin) -> dict[str, object]:
    return {"kind": twin.path_origin.kind, "name": twin.path_origin.name}


def path_meta(twin: Twin, first_origin: dict[str, object], changes: int) -> dict[str, object]:
    """The run's path description when ``changes`` new paths were set during it: the path in
    force at its end (the one its metrics measure against) and its origin, where the run
    started from (``first_path_origin``) and how many paths were set (``path_changes``)."""
    return {
        "path": twin.path.tolist(),
        "path_origin": _origin(twin),
        "first_path_origin": first_origin,
        "path_changes": changes,
    }


class RunRecorder:
    """Starts, feeds and ends the stored run of each mission (simulation thread only)."""

    def __init__(
        self,
        scenario: Scenario,
        sink: RunSink,
        mission: MissionTracker,
        events: EventLog | None = None,
    ) -> None:
        self._scenario = scenario
        self._sink = sink
        self._mission = mission
        self._events = events
        self._event_seq = 0 if events is None else events.latest_seq
        """The newest event seen: events after it belong to the run being recorded (those
        of the step that starts a mission too: its Start command, its mode change)."""
        self._pending_events: list[LoggedEvent] = []
        self._run: RunHandle | None = None
        self._run_mission = 0
        self._copied = 0
        self._pending: list[NDArray[np.float64]] = []
        self._flushed_at = 0.0
        self._capture = ReplayCapture()
        self._path_version = 0
        self._first_origin: dict[str, object] = {}

    def observe(self, twin: Twin) -> None:
        """Start, feed or end the stored run of the current mission (after every step)."""
        m = self._mission
        if self._run is None:
            if m.start_row is None or m.end_row is not None or m.missions == self._run_mission:
                self._skip_events()
                self._capture.observe(twin)
                return
            self._begin(twin, m.start_row)
        self._take_events()
        self._capture.observe(twin)
        rows = len(twin.log)
        if m.start_row is None or rows < self._copied:
            # The log was cleared under the run (a reset not sent through the session): the
            # rows since the last batch are gone.
            self._end(twin, "stopped")
            return
        if m.end_row is not None:
            self._copy_rows(twin, m.end_row)
            self._end(twin, END_STATUS.get(twin.mode, "stopped"))
        elif time.monotonic() - self._flushed_at >= RUN_FLUSH_S:
            self._copy_rows(twin, rows)
            self._flush()

    def end_now(self, twin: Twin) -> None:
        """End the stored run (if any) as "stopped", with the rows logged so far."""
        if self._run is None:
            return
        self._take_events()
        self._copy_rows(twin, len(twin.log))
        self._end(twin, "stopped")

    def _begin(self, twin: Twin, start_row: int) -> None:
        self._run = RunHandle(self._scenario.name)
        self._run_mission = self._mission.missions
        self._copied = start_row
        self._pending = []
        self._flushed_at = time.monotonic()
        sample = twin.sample_xy
        self._path_version = twin.snapshot.path_version
        self._first_origin = _origin(twin)
        meta: dict[str, object] = {
            "path": twin.path.tolist(),
            "path_origin": self._first_origin,
            "speed_mps": float(twin.snapshot.speed_set_mps),
            "sample_xy": None if sample is None else [float(v) for v in sample],
            "replay": {"nq": int(twin.sim.model.nq), "joints": qpos_layout(twin.sim.model)},
        }
        self._capture.begin(twin)
        self._sink(RunStarted(self._run, meta))

    def _skip_events(self) -> None:
        if self._events is not None:
            self._event_seq = self._events.latest_seq

    def _take_events(self) -> None:
        """The events since the last look belong to the run (their ``run`` is set)."""
        if self._events is None or self._events.latest_seq == self._event_seq:
            return
        new = self._events.since(self._event_seq)
        if new:
            self._event_seq = new[-1].seq
            for event in new:
                event.run = self._run
            self._pending_events += new

    def _copy_rows(self, twin: Twin, end: int) -> None:
        if end > self._copied:
            self._pending.append(twin.log.rows[self._copied : end].copy())
            self._copied = end

    def _flush(self) -> None:
        assert self._run is not None
        if self._pending_events:
            bodies = tuple(event.body() for event in self._pending_events)
            self._pending_events = []
            self._sink(RunLogged(self._run, bodies))
        frames = self._capture.take()
        if self._pending:
            pending = self._pending
            rows = pending[0] if len(pending) == 1 else np.concatenate(pending)
            self._pending = []
            self._sink(RunRows(self._run, rows, frames))
        elif frames is not None:
            self._sink(RunRows(self._run, np.zeros((0, len(MISSION_COLUMNS))), frames))
        self._flushed_at = time.monotonic()

    def _end(self, twin: Twin, status: str) -> None:
        assert self._run is not None
        self._flush()
        record = mission_record(twin, self._mission)
        changes = twin.snapshot.path_version - self._path_version
        update = path_meta(twin, self._first_origin, changes) if changes > 0 else None
        radius = self._scenario.drive.goal_radius_m
        self._sink(RunEnded(self._run, status, record, radius, update))
        self._capture.end()
        self._run = None
