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

``data`` is one batch of rows, row-major little-endian float64 (``n_rows × len(columns)``);
the rows of a run are its batches in ``seq`` order. Times are UTC ISO-8601 strings.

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
from dataclasses import dataclass
from datetime import UTC, datetime
from enum import StrEnum
from pathlib import Path
from types import TracebackType
from typing import Any

import numpy as np
from numpy.typing import NDArray

from server.telemetry import FrameLayout, csv_text

SCHEMA_VERSION = 1
"""The version of the tables below; a database of another version is refused."""

_SCHEMA = """
CREATE TABLE IF NOT EXISTS schema_version (
    id INTEGER PRIMARY KEY CHECK (id = 1),
    version INTEGER NOT NULL
);
CREATE TABLE IF NOT EXISTS runs (
    id INTEGER PRIMARY KEY AUTOINCREMENT,
    scenario TEXT NOT NULL,
    status TEXT NOT NULL
        CHECK (status IN ('running', 'done', 'failed', 'stopped', 'interrupted')),
    started_at TEXT NOT NULL,
    updated_at TEXT NOT NULL,
    ended_at TEXT,
    columns TEXT NOT NULL,
    meta TEXT NOT NULL,
    metrics TEXT,
    n_rows INTEGER NOT NULL DEFAULT 0,
    n_batches INTEGER NOT NULL DEFAULT 0
);
CREATE TABLE IF NOT EXISTS batches (
    run_id INTEGER NOT NULL REFERENCES runs (id),
    seq INTEGER NOT NULL,
    t_first REAL,
    t_last REAL,
    n_rows INTEGER NOT NULL,
    data BLOB NOT NULL,
    PRIMARY KEY (run_id, seq)
);
"""

_RUN_FIELDS = "id, scenario, status, started_at, ended_at, n_rows, meta"
_BUSY_TIMEOUT_S = 5.0
_MAX_IDLE_READERS = 8
_ROW_DTYPE = np.dtype("<f8")


class RunStatus(StrEnum):
    """The state of a stored run."""

    RUNNING = "running"
    DONE = "done"
    FAILED = "failed"
    STOPPED = "stopped"
    INTERRUPTED = "interrupted"
    """The process died while the run was running (set by :meth:`RunStore.recover`)."""


FINISH_STATUSES: frozenset[str] = frozenset({RunStatus.DONE, RunStatus.FAILED, RunStatus.STOPPED})
"""The statuses :meth:`RunStore.finish_run` accepts."""


class RunStoreError(Exception):
    """The store cannot do what was asked (bad input, wrong state, database failure)."""


class RunNotFound(RunStoreError, KeyError):  # noqa: N818 (the name the API promises)
    """No run has this id."""

    def __str__(self) -> str:
        return str(self.args[0]) if self.args else "run not found"


@dataclass(frozen=True)
class RunInfo:
    """One stored run, as listed (no telemetry, no metrics)."""

    id: int
    scenario: str
    status: str
    started_at: str
    """UTC ISO-8601."""
    ended_at: str | None
    """UTC ISO-8601; for an interrupted run, the time of its last commit; None while running."""
    n_rows: int
    meta: dict[str, object]


@dataclass(frozen=True)
class _OpenRun:
    """What the writer keeps of a run it started: enough to check a batch without a query."""

    n_columns: int
    t_index: int | None


def utc_now() -> datetime:
    """The current time, UTC (the store's default clock)."""
    return datetime.now(UTC)


def _iso(moment: datetime) -> str:
    if moment.tzinfo is None:
        raise RunStoreError("the store's clock must return timezone-aware datetimes")
    return moment.astimezone(UTC).isoformat(timespec="milliseconds")


def _json_default(value: object) -> object:
    """numpy scalars and arrays as plain Python values (everything else is refused)."""
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, np.ndarray):
        return value.tolist()
    raise TypeError(f"{type(value).__name__} is not JSON serialisable")


def _to_json(value: Mapping[str, object], what: str) -> str:
    """``value`` as JSON text; NaN and infinity are refused."""
    try:
        return json.dumps(dict(value), allow_nan=False, default=_json_default)
    except (TypeError, ValueError) as exc:
        raise RunStoreError(f"{what} cannot be stored as JSON: {exc}") from exc


def _from_json(text: str) -> dict[str, object]:
    value = json.loads(text)
    if not isinstance(value, dict):
        raise RunStoreError("corrupt database: a JSON field is not an object")
    return value


def _batch_bytes(rows: NDArray[np.float64], n_columns: int) -> tuple[NDArray[np.float64], bytes]:
    """Validated rows and their stored form; raises RunStoreError for bad shapes or values."""
    arr = np.asarray(rows)
    if arr.dtype.kind not in "fiu":
        raise RunStoreError(f"rows must be real numbers, not {arr.dtype}")
    if arr.ndim != 2 or arr.shape[1] != n_columns:
        raise RunStoreError(f"rows must have shape (k, {n_columns}), not {arr.shape}")
    if not np.isfinite(arr).all():
        raise RunStoreError("rows must be finite (NaN or infinity found); nothing was written")
    stored = arr.astype(_ROW_DTYPE, copy=False)
    return stored, stored.tobytes()


def _sqlite_error(exc: sqlite3.Error) -> RunStoreError:
    return RunStoreError(f"database error: {exc}")


def _connect(path: str) -> sqlite3.Connection:
    """A connection in autocommit mode (transactions are explicit), usable from any thread."""
    return sqlite3.connect(
        path, timeout=_BUSY_TIMEOUT_S, isolation_level=None, check_same_thread=False
    )


class _ReaderPool:
    """Idle read connections, reused; a reader holds one for the length of a read."""

    def __init__(self, path: str) -> None:
        self._path = path
        self._idle: list[sqlite3.Connection] = []
        self._lock = threading.Lock()
        self._closed = False

    def _acquire(self) -> sqlite3.Connection:
        with self._lock:
            if self._closed:
                raise RunStoreError("the run store is closed")
            if self._idle:
                return self._idle.pop()
        conn = _connect(self._path)
        conn.execute("PRAGMA query_only = ON")
        return conn

    def _release(self, conn: sqlite3.Connection) -> None:
        with self._lock:
            if not self._closed and len(self._idle) < _MAX_IDLE_READERS:
                self._idle.append(conn)
                return
        conn.close()

    @contextmanager
    def transaction(self) -> Iterator[sqlite3.Connection]:
        """A connection inside one read transaction: every query sees the same snapshot."""
        conn = self._acquire()
        try:
            conn.execute("BEGIN")
            yield conn
            conn.execute("COMMIT")
        except sqlite3.Error as exc:
            raise _sqlite_error(exc) from exc
        finally:
            if conn.in_transaction:
                conn.rollback()
            self._release(conn)

    def close(self) -> None:
        """Close the idle connections; busy ones are closed when their read ends."""
        with self._lock:
            self._closed = True
            idle, self._idle = self._idle, []
        for conn in idle:
            conn.close()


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
        self._open: dict[int, _OpenRun] = {}
        try:
            self._writer: sqlite3.Connection | None = _connect(self._path)
            self._configure_writer(self._writer)
            self._create_schema(self._writer)
        except sqlite3.Error as exc:
            self._close_writer()
            raise RunStoreError(f"cannot open run store {self._path!r}: {exc}") from exc
        except RunStoreError:
            self._close_writer()
            raise
        self._readers = _ReaderPool(self._path)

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
            for statement in _SCHEMA.split(";"):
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
            try:
                conn.execute("BEGIN IMMEDIATE")
                yield conn
                conn.execute("COMMIT")
            except sqlite3.Error as exc:
                raise _sqlite_error(exc) from exc
            finally:
                if conn.in_transaction:
                    conn.rollback()

    def _now(self) -> str:
        return _iso(self._clock())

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
        meta_json = _to_json(meta, "meta")
        now = self._now()
        with self._write() as conn:
            cursor = conn.execute(
                "INSERT INTO runs (scenario, status, started_at, updated_at, columns, meta)"
                " VALUES (?, ?, ?, ?, ?, ?)",
                (scenario, RunStatus.RUNNING.value, now, now, json.dumps(layout.names), meta_json),
            )
            run_id = cursor.lastrowid
            assert run_id is not None
        self._open[run_id] = _OpenRun(len(layout), layout.index.get("t"))
        return run_id

    def _open_run(self, run_id: int) -> _OpenRun:
        """The writer's record of a running run it started; raises for any other run."""
        run = self._open.get(run_id)
        if run is not None:
            return run
        info = self.get_run(run_id)  # raises RunNotFound
        raise RunStoreError(
            f"run {run_id} is {info.status}; only the store that started a running run writes it"
        )

    def append_rows(self, run_id: int, rows: NDArray[np.float64]) -> None:
        """Store ``rows`` (shape (k, len(columns)), finite) at the end of the run, atomically.

        One transaction per call; an empty batch writes nothing. Bad rows raise RunStoreError
        and nothing is written.
        """
        run = self._open_run(run_id)
        stored, data = _batch_bytes(rows, run.n_columns)
        k = stored.shape[0]
        if k == 0:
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

    def finish_run(self, run_id: int, status: str, metrics: Mapping[str, object]) -> None:
        """End a running run with ``status`` ("done", "failed" or "stopped") and its metrics."""
        if status not in FINISH_STATUSES:
            raise RunStoreError(
                f"a run finishes as one of {sorted(FINISH_STATUSES)}, not {status!r}"
            )
        self._open_run(run_id)
        metrics_json = _to_json(metrics, "metrics")
        now = self._now()
        with self._write() as conn:
            updated = conn.execute(
                "UPDATE runs SET status = ?, metrics = ?, ended_at = ?, updated_at = ?"
                " WHERE id = ? AND status = ?",
                (str(status), metrics_json, now, now, run_id, RunStatus.RUNNING.value),
            )
            if updated.rowcount != 1:
                raise RunStoreError(f"run {run_id} is no longer running")
        self._open.pop(run_id, None)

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

    @staticmethod
    def _info(row: tuple[Any, ...]) -> RunInfo:
        run_id, scenario, status, started_at, ended_at, n_rows, meta = row
        return RunInfo(
            id=int(run_id),
            scenario=str(scenario),
            status=str(status),
            started_at=str(started_at),
            ended_at=None if ended_at is None else str(ended_at),
            n_rows=int(n_rows),
            meta=_from_json(str(meta)),
        )

    @staticmethod
    def _fetch_one(conn: sqlite3.Connection, sql: str, run_id: int) -> tuple[Any, ...]:
        row: tuple[Any, ...] | None = conn.execute(sql, (run_id,)).fetchone()
        if row is None:
            raise RunNotFound(f"no run with id {run_id}")
        return row

    def list_runs(self) -> list[RunInfo]:
        """Every run, newest first."""
        with self._readers.transaction() as conn:
            rows = conn.execute(f"SELECT {_RUN_FIELDS} FROM runs ORDER BY id DESC").fetchall()
        return [self._info(row) for row in rows]

    def get_run(self, run_id: int) -> RunInfo:
        """The run ``run_id``; raises RunNotFound."""
        with self._readers.transaction() as conn:
            row = self._fetch_one(conn, f"SELECT {_RUN_FIELDS} FROM runs WHERE id = ?", run_id)
        return self._info(row)

    def metrics(self, run_id: int) -> dict[str, object] | None:
        """The metrics of a finished run; None while it runs or if it was interrupted."""
        with self._readers.transaction() as conn:
            (text,) = self._fetch_one(conn, "SELECT metrics FROM runs WHERE id = ?", run_id)
        return None if text is None else _from_json(str(text))

    def _stored_rows(self, run_id: int) -> tuple[tuple[str, ...], NDArray[Any]]:
        """The column names and a read-only view of every committed row, one snapshot."""
        with self._readers.transaction() as conn:
            (names_json,) = self._fetch_one(conn, "SELECT columns FROM runs WHERE id = ?", run_id)
            batches = conn.execute(
                "SELECT n_rows, data FROM batches WHERE run_id = ? ORDER BY seq", (run_id,)
            ).fetchall()
        names = tuple(str(n) for n in json.loads(str(names_json)))
        n_rows = sum(int(k) for k, _ in batches)
        data = b"".join(bytes(blob) for _, blob in batches)
        if len(data) != n_rows * len(names) * _ROW_DTYPE.itemsize:
            raise RunStoreError(f"corrupt database: run {run_id} has a batch of the wrong size")
        flat = np.frombuffer(data, dtype=_ROW_DTYPE)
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

    def telemetry_csv(self, run_id: int) -> str:
        """The run's telemetry as CSV, exactly as the headless run writes it."""
        return csv_text(self.columns(run_id))

    def integrity_ok(self) -> bool:
        """Whether SQLite's ``PRAGMA integrity_check`` finds the database sound."""
        with self._readers.transaction() as conn:
            result = conn.execute("PRAGMA integrity_check").fetchall()
        return [tuple(r) for r in result] == [("ok",)]
