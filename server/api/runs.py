"""Stored missions: the run writer (missions → SQLite, off the simulation thread) and
``/api/runs``.

The simulation thread sends ``RunEvent``s (``server.api.host``) to ``RunWriter.put``, a
queue's put. The writer's one thread starts each run, appends its batches of telemetry rows
(one per second of wall time, one transaction each) and finishes it with the metrics that
``GET /api/mission/metrics`` gives, computed here from the mission's record.
"""

from __future__ import annotations

import logging
import queue
import threading
from typing import Annotated, Any

from fastapi import APIRouter, Depends, Path
from fastapi.responses import JSONResponse, Response
from starlette import status
from starlette.requests import HTTPConnection

from server.report.mission_facts import mission_metrics
from server.run_store import RunNotFound, RunStore
from server.telemetry import MISSION_COLUMNS

from .errors import ApiError, responses
from .models import RunList, RunSummary
from .run_events import RunEnded, RunEvent, RunRows, RunStarted
from .views import json_safe

log = logging.getLogger("rovertwin.api")

router = APIRouter(prefix="/api", tags=["runs"])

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
            self.store.append_rows(handle.run_id, event.rows)
        elif isinstance(event, RunEnded):
            self.store.finish_run(handle.run_id, event.status, stored_metrics(event))


def get_store(conn: HTTPConnection) -> RunStore:
    """The app's run store (opened by the lifespan)."""
    store = getattr(conn.app.state, "run_store", None)
    if not isinstance(store, RunStore):
        raise RuntimeError("the run store is missing: is the app's lifespan running?")
    return store


StoreDep = Annotated[RunStore, Depends(get_store)]
RunId = Annotated[
    int, Path(alias="id", ge=1, le=2**62, description="The run's id (`GET /api/runs`).")
]


def _not_found(run_id: int) -> ApiError:
    return ApiError(status.HTTP_404_NOT_FOUND, "not_found", f"no run with id {run_id}", "id")


@router.get("/runs", response_model=RunList, responses=responses(503))
def list_runs(store: StoreDep) -> RunList:
    """Every stored mission, newest first (telemetry and metrics have their own URLs)."""
    fields = RunSummary.model_fields
    return RunList(
        runs=[
            RunSummary.model_validate({k: v for k, v in vars(r).items() if k in fields})
            for r in store.list_runs()
        ]
    )


@router.get("/runs/{id}/metrics", response_model=dict[str, Any], responses=responses(404, 409))
def run_metrics(store: StoreDep, run_id: RunId) -> JSONResponse:
    """A finished run's metrics, as `GET /api/mission/metrics` gave them when it ended.

    404 `not_found` for an unknown id; 409 `no_metrics` while it runs or if it was
    interrupted.
    """
    try:
        values = store.metrics(run_id)
        if values is None:
            state = store.get_run(run_id).status
    except RunNotFound:
        raise _not_found(run_id) from None
    if values is None:
        raise ApiError(
            status.HTTP_409_CONFLICT,
            "no_metrics",
            f"run {run_id} is {state}: only a finished run has metrics",
        )
    return JSONResponse(values)


@router.get(
    "/runs/{id}/telemetry.csv",
    response_class=Response,
    responses={
        200: {"content": {"text/csv": {}}, "description": "telemetry.csv"},
        **responses(404),
    },
)
def run_telemetry_csv(store: StoreDep, run_id: RunId) -> Response:
    """A run's telemetry as CSV (as `rovertwin run` writes `telemetry.csv`), rows stored so far."""
    try:
        text = store.telemetry_csv(run_id)
    except RunNotFound:
        raise _not_found(run_id) from None
    return Response(
        text,
        media_type="text/csv",
        headers={"Content-Disposition": f'attachment; filename="run-{run_id}.csv"'},
    )
