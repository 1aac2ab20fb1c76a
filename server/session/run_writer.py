"""The run writer: missions → SQLite, off the simulation thread.

The simulation thread sends ``RunEvent``s (``server.session.run_events``) to
``RunWriter.put``, a queue's put. The writer's one thread starts each run, appends its
batches of telemetry rows (one per second of wall time, one transaction each) and finishes
it with the metrics that ``GET /api/mission/metrics`` gives, computed here from the
mission's record.
"""

from __future__ import annotations

import logging
import queue
import threading
from typing import Any

from server.report.json_values import json_safe
from server.report.mission_facts import mission_metrics
from server.session.run_events import RunEnded, RunEvent, RunLogged, RunRows, RunStarted
from server.store.run_store import RunStore
from server.twin.telemetry import MISSION_COLUMNS

log = logging.getLogger("rovertwin.runs")

WRITER_CLOSE_TIMEOUT_S = 10.0
"""How long shutdown waits for the writer to store what is queued [s]."""


def stored_metrics(event: RunEnded) -> dict[str, Any]:
    """The metrics of an ended mission, exactly as ``GET /api/mission/metrics`` answers them."""
    values = mission_metrics(event.record, event.goal_radius_m)
    values["scenario"] = event.handle.scenario
    safe: dict[str, Any] = json_safe(values)
    return safe


class RunWriter:
    """Writes run events to a ``RunStore`` on its own thread, in the order they were put."""

    def __init__(self, store: RunStore) -> None:
        self.store = store
        self._queue: queue.SimpleQueue[RunEvent | None] = queue.SimpleQueue()
        self._idle = threading.Condition()
        self._pending = 0
        self._thread = threading.Thread(target=self._loop, name="run-writer", daemon=True)
        self._thread.start()

    def put(self, event: RunEvent) -> None:
        """Queue an event (never blocks; safe from any thread)."""
        with self._idle:
            self._pending += 1
        self._queue.put(event)

    def wait_idle(self, timeout_s: float = 5.0) -> bool:
        """Wait until every queued event was written; False at the timeout."""
        with self._idle:
            return self._idle.wait_for(lambda: self._pending == 0, timeout_s)

    def close(self, timeout_s: float = WRITER_CLOSE_TIMEOUT_S) -> None:
        """Write what is queued, then stop the thread."""
        self._queue.put(None)
        self._thread.join(timeout_s)
        if self._thread.is_alive():
            log.error("the run writer did not finish in %.0f s; runs may be interrupted", timeout_s)

    def _loop(self) -> None:
        while (event := self._queue.get()) is not None:
            try:
                self._write(event)
            except Exception:  # a store failure must not end the writer: log it, go on
                log.exception(
                    "cannot store %s of run %s", type(event).__name__, event.handle.run_id
                )
            finally:
                with self._idle:
                    self._pending -= 1
                    self._idle.notify_all()

    def _write(self, event: RunEvent) -> None:
        handle = event.handle
        if handle.broken:
            return
        if isinstance(event, RunStarted):
            try:
                handle.run_id = self.store.start_run(handle.scenario, MISSION_COLUMNS, event.meta)
            except Exception:
                handle.broken = True
                raise
            return
        assert handle.run_id is not None
        if isinstance(event, RunRows):
            self.store.append_rows(handle.run_id, event.rows, event.frames)
        elif isinstance(event, RunLogged):
            self.store.append_events(handle.run_id, event.events)
        elif isinstance(event, RunEnded):
            metrics = stored_metrics(event)
            self.store.finish_run(handle.run_id, event.status, metrics, event.meta_update)
