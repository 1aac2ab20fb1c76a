"""Persistence of missions in SQLite: each run's telemetry and metrics, written as they happen.

A run survives a crash or restart of the server: every call to :meth:`RunStore.append_rows`
is one committed transaction, so a reopened store holds every batch that was committed
before the process died (and none that was not), and :meth:`RunStore.recover` marks the
runs that were still running as ``"interrupted"``.

Schema (version 1)::

    schema_version(id = 1, version)
    runs(id, scenario, status, started_at, updated_at, ended_at,
         columns JSON, meta JSON, metrics JSON | NULL, n_rows, n_batches)
    batches(run_id → runs.id, seq, t_first, t_last, n_rows, data BLOB)   -- key (run_id, seq)
    events(run_id → runs.id, seq, kind, mission_time_s, body JSON)       -- key (run_id, seq)

``data`` is one batch of rows, row-major little-endian float64 (``n_rows × len(columns)``);
the rows of a run are its batches in ``seq`` order. Times are UTC ISO-8601 strings. The
``events`` table is ``server.store.event_table``'s, the replay frames beside the batches
``server.store.replay_frames``'s; this class owns the connections and the runs' rows.

Threads and connections: the database is in WAL mode, so readers never block the writer and
always read a committed snapshot. All writes go through one connection, shared by the
threads that write and serialised by a lock (the server writes from one thread; a request
thread may still start a run). Reads use a small pool of separate connections, one per
concurrent reader, each read being one transaction: a reader sees a batch whole or not at
all. Only one process may write to a database; a run is written only by the store that
started it.

Durability: ``synchronous=NORMAL`` in WAL mode keeps every commit through a crash or kill of
the process; a power loss or OS crash may lose the last commits, never consistency.
"""

from __future__ import annotations

import json
import os
import sqlite3
import threading
from collections.abc import Callable, Iterator, Mapping, Sequence
from contextlib import contextmanager
from datetime import datetime
from pathlib import Path
from types import TracebackType
from typing import Any

import numpy as np
from numpy.typing import NDArray

from server.store.db import (
    RUN_FIELDS,
    SCHEMA,
    SCHEMA_VERSION,
    ReaderPool,
    connect,
    fetch_one,
    transaction,
)
from server.store.event_table import EVENTS_SCHEMA, event_rows, insert_events, read_events
from server.store.records import (
    FINISH_STATUSES,
    ROW_DTYPE,
    OpenRun,
    RunInfo,
    RunNotFound,
    RunStatus,
    RunStoreError,
    batch_bytes,
    from_json,
    iso,
    run_info,
    to_json,
    utc_now,
)
from server.store.replay_frames import REPLAY_SCHEMA, ReplayFrames, insert_frames, read_replay
from server.twin.telemetry import FrameLayout, csv_text

__all__ = [
    "FINISH_STATUSES",
    "SCHEMA_VERSION",
    "RunInfo",
    "RunNotFound",
    "RunStatus",
    "RunStore",
    "RunStoreError",
    "utc_now",
]


class RunStore:
    """Runs, their telemetry and metrics, in one SQLite database file (see the module doc)."""

    def __init__(
        self, path: str | os.PathLike[str], *, clock: Callable[[], datetime] = utc_now
    ) -> None:
        """Open or create the database at ``path``; its folder must exist.

        ``clock`` gives the timestamps (timezone-aware); tests and the runner may pass theirs.
        """
        self._path = self._checked_path(path)
        self._clock = clock
        self._write_lock = threading.Lock()
        self._open: dict[int, OpenRun] = {}
        try:
            self._writer: sqlite3.Connection | None = connect(self._path)
            self._check_file(self._writer)
            self._configure_writer(self._writer)
            self._create_schema(self._writer)
        except sqlite3.Error as exc:
            self._close_writer()
            raise RunStoreError(f"cannot open run store {self._path!r}: {exc}") from exc
        except RunStoreError:
            self._close_writer()
            raise
        self._readers = ReaderPool(self._path)

    @staticmethod
    def _checked_path(path: str | os.PathLike[str]) -> str:
        text = os.fspath(path)
        if text in ("", ":memory:"):
            raise RunStoreError("the run store needs a database file path")
        folder = Path(text).parent
        if not folder.is_dir():
            raise RunStoreError(f"the folder of the run store does not exist: {folder}")
        return text

    @staticmethod
    def _check_file(conn: sqlite3.Connection) -> None:
        """Refuse a damaged database (``PRAGMA quick_check``) and one of another program
        (tables, but no ``schema_version``), before anything is written to it."""
        problems = [str(row[0]) for row in conn.execute("PRAGMA quick_check(3)").fetchall()]
        if problems != ["ok"]:
            found = " ".join(" ".join(problems).split())  # one line
            raise RunStoreError(f"the database is damaged ({found[:200]})")
        tables = {
            str(row[0])
            for row in conn.execute("SELECT name FROM sqlite_master WHERE type = 'table'")
        }
        tables.discard("sqlite_sequence")
        if tables and "schema_version" not in tables:
            shown = ", ".join(sorted(tables)[:5])
            raise RunStoreError(f"the database is not a rovertwin run store (its tables: {shown})")

    @staticmethod
    def _configure_writer(conn: sqlite3.Connection) -> None:
        mode = conn.execute("PRAGMA journal_mode = WAL").fetchone()[0]
        if str(mode).lower() != "wal":
            raise RunStoreError(f"the database cannot use WAL mode (journal mode {mode!r})")
        conn.execute("PRAGMA synchronous = NORMAL")
        conn.execute("PRAGMA foreign_keys = ON")

    @staticmethod
    def _create_schema(conn: sqlite3.Connection) -> None:
        conn.execute("BEGIN IMMEDIATE")
        try:
            for statement in (SCHEMA + EVENTS_SCHEMA + REPLAY_SCHEMA).split(";"):
                if statement.strip():
                    conn.execute(statement)
            conn.execute(
                "INSERT OR IGNORE INTO schema_version (id, version) VALUES (1, ?)",
                (SCHEMA_VERSION,),
            )
            version = conn.execute("SELECT version FROM schema_version").fetchone()[0]
            if version != SCHEMA_VERSION:
                raise RunStoreError(
                    f"run store schema version {version}, this code reads {SCHEMA_VERSION}"
                )
            conn.execute("COMMIT")
        finally:
            if conn.in_transaction:
                conn.rollback()

    def _close_writer(self) -> None:
        writer = getattr(self, "_writer", None)
        self._writer = None
        if writer is not None:
            writer.close()

    # -- life cycle ---------------------------------------------------------------------------

    def close(self) -> None:
        """Close the database (after every thread has finished using the store)."""
        with self._write_lock:
            self._readers.close()
            self._close_writer()

    def __enter__(self) -> RunStore:
        return self

    def __exit__(
        self,
        exc_type: type[BaseException] | None,
        exc: BaseException | None,
        tb: TracebackType | None,
    ) -> None:
        self.close()

    # -- transactions -------------------------------------------------------------------------

    @contextmanager
    def _write(self) -> Iterator[sqlite3.Connection]:
        """The writer connection inside one write transaction, committed on a clean exit."""
        with self._write_lock:
            conn = self._writer
            if conn is None:
                raise RunStoreError("the run store is closed")
            with transaction(conn, "BEGIN IMMEDIATE"):
                yield conn

    def _now(self) -> str:
        return iso(self._clock())

    # -- writing ------------------------------------------------------------------------------

    def start_run(self, scenario: str, columns: Sequence[str], meta: Mapping[str, object]) -> int:
        """A new run, status "running", started now; returns its id.

        ``columns`` names the telemetry columns (unique; ``t`` [s], if present, is indexed per
        batch); ``meta`` is any JSON-serialisable description (path, speed, sample, …).
        """
        if not scenario:
            raise RunStoreError("a run needs a scenario name")
        if isinstance(columns, str):
            raise RunStoreError("columns must be a sequence of names, not one string")
        try:
            layout = FrameLayout(columns)
        except ValueError as exc:
            raise RunStoreError(str(exc)) from exc
        if not layout.names or not all(isinstance(n, str) and n for n in layout.names):
            raise RunStoreError("a run needs at least one column, each a non-empty name")
        meta_json = to_json(meta, "meta")
        now = self._now()
        with self._write() as conn:
            cursor = conn.execute(
                "INSERT INTO runs (scenario, status, started_at, updated_at, columns, meta)"
                " VALUES (?, ?, ?, ?, ?, ?)",
                (scenario, RunStatus.RUNNING.value, now, now, json.dumps(layout.names), meta_json),
            )
            run_id = cursor.lastrowid
            assert run_id is not None
        self._open[run_id] = OpenRun(len(layout), layout.index.get("t"))
        return run_id

    def _open_run(self, run_id: int) -> OpenRun:
        """The writer's record of a running run it started; raises for any other run."""
        run = self._open.get(run_id)
        if run is not None:
            return run
        info = self.get_run(run_id)  # raises RunNotFound
        raise RunStoreError(
            f"run {run_id} is {info.status}; only the store that started a running run writes it"
        )

    def append_rows(
        self,
        run_id: int,
        rows: NDArray[np.float64],
        frames: NDArray[np.float64] | None = None,
    ) -> None:
        """Store ``rows`` (shape (k, len(columns)), finite) at the end of the run, atomically,
        with the replay ``frames`` of the same steps (``server.store.replay_frames``).

        One transaction per call; an empty batch writes nothing. Bad rows or frames raise
        RunStoreError and nothing is written.
        """
        run = self._open_run(run_id)
        stored, data = batch_bytes(rows, run.n_columns)
        k = stored.shape[0]
        if k == 0:
            if frames is not None and len(frames):
                with self._write() as conn:
                    insert_frames(conn, run_id, frames)
            return
        t_first = t_last = None
        if run.t_index is not None:
            t_first, t_last = float(stored[0, run.t_index]), float(stored[-1, run.t_index])
        now = self._now()
        with self._write() as conn:
            inserted = conn.execute(
                "INSERT INTO batches (run_id, seq, t_first, t_last, n_rows, data)"
                " SELECT id, n_batches, ?, ?, ?, ? FROM runs WHERE id = ? AND status = ?",
                (t_first, t_last, k, data, run_id, RunStatus.RUNNING.value),
            )
            if inserted.rowcount != 1:
                raise RunStoreError(f"run {run_id} is no longer running")
            conn.execute(
                "UPDATE runs SET n_rows = n_rows + ?, n_batches = n_batches + 1, updated_at = ?"
                " WHERE id = ?",
                (k, now, run_id),
            )
            insert_frames(conn, run_id, frames)

    def finish_run(
        self,
        run_id: int,
        status: str,
        metrics: Mapping[str, object],
        meta_update: Mapping[str, object] | None = None,
    ) -> None:
        """End a running run with ``status`` ("done", "failed" or "stopped") and its metrics;
        ``meta_update``: keys of its description that changed during the run (they replace
        those given at ``start_run``)."""
        if status not in FINISH_STATUSES:
            raise RunStoreError(
                f"a run finishes as one of {sorted(FINISH_STATUSES)}, not {status!r}"
            )
        self._open_run(run_id)
        metrics_json = to_json(metrics, "metrics")
        now = self._now()
        with self._write() as conn:
            meta_json: str | None = None
            if meta_update:
                row = conn.execute("SELECT meta FROM runs WHERE id = ?", (run_id,)).fetchone()
                meta = json.loads(row[0]) if row is not None and row[0] else {}
                meta_json = to_json({**meta, **meta_update}, "meta")
            updated = conn.execute(
                "UPDATE runs SET status = ?, metrics = ?, ended_at = ?, updated_at = ?,"
                " meta = COALESCE(?, meta) WHERE id = ? AND status = ?",
                (str(status), metrics_json, now, now, meta_json, run_id, RunStatus.RUNNING.value),
            )
            if updated.rowcount != 1:
                raise RunStoreError(f"run {run_id} is no longer running")
        self._open.pop(run_id, None)

    def append_events(self, run_id: int, events: Sequence[Mapping[str, object]]) -> None:
        """Store event-log entries of a running run (each a JSON object with ``seq``, ``kind``
        and ``mission_time_s``, as ``GET /api/events`` answers them), in one transaction
        (``server.store.event_table``)."""
        self._open_run(run_id)
        rows = event_rows(run_id, events)
        if not rows:
            return
        with self._write() as conn:
            insert_events(conn, rows)

    def events(self, run_id: int) -> list[dict[str, object]]:
        """The run's stored events, oldest first (``run_id`` set in each); RunNotFound."""
        with self._readers.transaction() as conn:
            return read_events(conn, run_id)

    def recover(self) -> list[int]:
        """Mark the runs left "running" by a previous process as "interrupted"; their ids.

        Their rows are kept; ``ended_at`` becomes the time of their last commit. Runs this
        store started itself are left alone, so calling it at any time is safe.
        """
        with self._write() as conn:
            running = [
                int(row[0])
                for row in conn.execute(
                    "SELECT id FROM runs WHERE status = ? ORDER BY id", (RunStatus.RUNNING.value,)
                )
            ]
            stale = [run_id for run_id in running if run_id not in self._open]
            conn.executemany(
                "UPDATE runs SET status = ?, ended_at = updated_at WHERE id = ?",
                [(RunStatus.INTERRUPTED.value, run_id) for run_id in stale],
            )
        return stale

    # -- reading ------------------------------------------------------------------------------

    def list_runs(self) -> list[RunInfo]:
        """Every run, newest first."""
        with self._readers.transaction() as conn:
            rows = conn.execute(f"SELECT {RUN_FIELDS} FROM runs ORDER BY id DESC").fetchall()
        return [run_info(row) for row in rows]

    def get_run(self, run_id: int) -> RunInfo:
        """The run ``run_id``; raises RunNotFound."""
        with self._readers.transaction() as conn:
            row = fetch_one(conn, f"SELECT {RUN_FIELDS} FROM runs WHERE id = ?", run_id)
        return run_info(row)

    def metrics(self, run_id: int) -> dict[str, object] | None:
        """The metrics of a finished run; None while it runs or if it was interrupted."""
        with self._readers.transaction() as conn:
            (text,) = fetch_one(conn, "SELECT metrics FROM runs WHERE id = ?", run_id)
        return None if text is None else from_json(str(text))

    def _stored_rows(self, run_id: int) -> tuple[tuple[str, ...], NDArray[Any]]:
        """The column names and a read-only view of every committed row, one snapshot."""
        with self._readers.transaction() as conn:
            (names_json,) = fetch_one(conn, "SELECT columns FROM runs WHERE id = ?", run_id)
            batches = conn.execute(
                "SELECT n_rows, data FROM batches WHERE run_id = ? ORDER BY seq", (run_id,)
            ).fetchall()
        names = tuple(str(n) for n in json.loads(str(names_json)))
        n_rows = sum(int(k) for k, _ in batches)
        data = b"".join(bytes(blob) for _, blob in batches)
        if len(data) != n_rows * len(names) * ROW_DTYPE.itemsize:
            raise RunStoreError(f"corrupt database: run {run_id} has a batch of the wrong size")
        flat = np.frombuffer(data, dtype=ROW_DTYPE)
        return names, flat.reshape(n_rows, len(names))

    def rows(self, run_id: int) -> tuple[tuple[str, ...], NDArray[np.float64]]:
        """The column names and every committed row of the run, shape (n_rows, columns)."""
        names, stored = self._stored_rows(run_id)
        return names, stored.astype(np.float64)

    def columns(self, run_id: int) -> dict[str, NDArray[np.float64]]:
        """Column name → every committed value of the run (as ``TelemetryLog.columns``)."""
        names, stored = self._stored_rows(run_id)
        by_column = np.ascontiguousarray(stored.T, dtype=np.float64)
        return {name: by_column[i] for i, name in enumerate(names)}

    def replay_frames(self, run_id: int) -> ReplayFrames:
        """The run's replay frames (every committed one: a running run's so far); raises
        RunNotFound (``server.store.replay_frames``)."""
        with self._readers.transaction() as conn:
            return read_replay(conn, run_id)

    def telemetry_csv(self, run_id: int) -> str:
        """The run's telemetry as CSV, exactly as the headless run writes it."""
        return csv_text(self.columns(run_id))

    def integrity_ok(self) -> bool:
        """Whether SQLite's ``PRAGMA integrity_check`` finds the database sound."""
        with self._readers.transaction() as conn:
            result = conn.execute("PRAGMA integrity_check").fetchall()
        return [tuple(r) for r in result] == [("ok",)]
