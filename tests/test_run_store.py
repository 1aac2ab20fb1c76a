"""The run store: rows and metrics round trip, crash recovery, concurrent readers."""

from __future__ import annotations

import math
import os
import signal
import sqlite3
import subprocess
import sys
import threading
import time
from collections.abc import Callable
from datetime import UTC, datetime, timedelta
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from numpy.typing import NDArray

from server.control.arm_modes import ARM_MODES
from server.store.run_store import RunNotFound, RunStore, RunStoreError
from server.twin.mission_modes import GRASP_STATES
from server.twin.telemetry import CSV_COLUMNS, MISSION_COLUMNS, PHASES, csv_text

ROOT = Path(__file__).resolve().parent.parent
BATCH = 25


def mission_rows(k: int, first: int = 0, seed: int = 1) -> NDArray[np.float64]:
    """``k`` mission frames with random values, valid codes and t = 0.04 s × frame number."""
    rng = np.random.default_rng(seed + first)
    rows = rng.normal(scale=3.0, size=(k, len(MISSION_COLUMNS)))
    index = {name: i for i, name in enumerate(MISSION_COLUMNS)}
    rows[:, index["t"]] = 0.04 * np.arange(first, first + k)
    rows[:, index["phase"]] = rng.integers(0, len(PHASES), size=k)
    rows[:, index["arm_mode"]] = rng.integers(0, len(ARM_MODES), size=k)
    rows[:, index["grasp"]] = rng.integers(0, len(GRASP_STATES), size=k)
    return rows


def as_columns(rows: NDArray[np.float64]) -> dict[str, NDArray[np.float64]]:
    return {name: rows[:, i].copy() for i, name in enumerate(MISSION_COLUMNS)}


def same_bits(a: NDArray[Any], b: NDArray[Any]) -> bool:
    return a.shape == b.shape and a.tobytes() == b.tobytes()


@pytest.fixture
def store(tmp_path: Path):
    with RunStore(tmp_path / "runs.db") as opened:
        yield opened


def test_rows_round_trip_bit_exact(store: RunStore) -> None:
    batches = [mission_rows(BATCH), mission_rows(1, first=BATCH), mission_rows(24, first=26)]
    batches[1][0, 2:6] = [-0.0, 5e-324, 1.7976931348623157e308, math.pi]  # sign, subnormal, max
    run_id = store.start_run("path1", MISSION_COLUMNS, {"speed_mps": 0.3})
    for batch in batches:
        store.append_rows(run_id, batch)
    expected = np.vstack(batches)

    names, rows = store.rows(run_id)
    assert names == MISSION_COLUMNS
    assert same_bits(rows, expected)
    columns = store.columns(run_id)
    assert list(columns) == list(MISSION_COLUMNS)
    for i, name in enumerate(MISSION_COLUMNS):
        assert same_bits(columns[name], expected[:, i]), name
    info = store.get_run(run_id)
    assert (info.n_rows, info.status, info.scenario) == (50, "running", "path1")
    assert info.meta == {"speed_mps": 0.3}
    assert info.ended_at is None


def test_batches_are_stored_one_blob_each_with_their_time_span(tmp_path: Path) -> None:
    with RunStore(tmp_path / "runs.db") as store:
        run_id = store.start_run("path1", MISSION_COLUMNS, {})
        store.append_rows(run_id, mission_rows(BATCH))
        store.append_rows(run_id, mission_rows(BATCH, first=BATCH))
        store.append_rows(run_id, mission_rows(0))  # an empty batch writes nothing
    with sqlite3.connect(tmp_path / "runs.db") as conn:
        rows = conn.execute(
            "SELECT seq, t_first, t_last, n_rows, length(data) FROM batches ORDER BY seq"
        ).fetchall()
        version = conn.execute("SELECT version FROM schema_version").fetchall()
        mode = conn.execute("PRAGMA journal_mode").fetchone()
    conn.close()
    size = BATCH * len(MISSION_COLUMNS) * 8
    assert rows == [(0, 0.0, 0.04 * 24, BATCH, size), (1, 0.04 * 25, 0.04 * 49, BATCH, size)]
    assert version == [(1,)]
    assert mode == ("wal",)


def test_metrics_round_trip_and_finish(store: RunStore) -> None:
    run_id = store.start_run("path1", MISSION_COLUMNS, {"path": "path1.csv", "sample": [1.0, 2]})
    store.append_rows(run_id, mission_rows(BATCH))
    assert store.metrics(run_id) is None
    metrics = {
        "mission_success": True,
        "rms_cross_track_m": np.float64(0.0123456789012345),
        "n_warnings": np.int64(3),
        "mode_times": {"approach": 1.5, "grasp": 2.25},
        "ik_times_s": np.array([0.001, 0.002]),
        "failure_reason": None,
    }
    store.finish_run(run_id, "done", metrics)

    assert store.metrics(run_id) == {
        "mission_success": True,
        "rms_cross_track_m": 0.0123456789012345,
        "n_warnings": 3,
        "mode_times": {"approach": 1.5, "grasp": 2.25},
        "ik_times_s": [0.001, 0.002],
        "failure_reason": None,
    }
    info = store.get_run(run_id)
    assert info.status == "done"
    assert info.ended_at is not None and info.ended_at >= info.started_at
    assert info.meta == {"path": "path1.csv", "sample": [1.0, 2]}
    with pytest.raises(RunStoreError, match="done"):
        store.append_rows(run_id, mission_rows(BATCH))
    with pytest.raises(RunStoreError, match="done"):
        store.finish_run(run_id, "failed", {})
    assert store.get_run(run_id).n_rows == BATCH


def test_csv_equals_csv_text_of_the_same_columns(store: RunStore) -> None:
    rows = np.vstack([mission_rows(BATCH), mission_rows(7, first=BATCH)])
    run_id = store.start_run("path1", MISSION_COLUMNS, {})
    store.append_rows(run_id, rows[:BATCH])
    store.append_rows(run_id, rows[BATCH:])
    text = store.telemetry_csv(run_id)
    assert text == csv_text(as_columns(rows))
    assert text.splitlines()[0].split(",") == list(CSV_COLUMNS)
    assert len(text.splitlines()) == 1 + len(rows)


def test_csv_of_a_run_without_rows_is_its_header(store: RunStore) -> None:
    run_id = store.start_run("path1", ("t", "x"), {})
    assert store.telemetry_csv(run_id) == "t,sim_time_s,x\n"
    assert all(len(values) == 0 for values in store.columns(run_id).values())


def test_list_runs_newest_first_with_row_counts(tmp_path: Path) -> None:
    start = datetime(2026, 5, 1, 12, 0, tzinfo=UTC)
    ticks = iter(range(1000))

    def clock() -> datetime:
        return start + timedelta(seconds=next(ticks))

    with RunStore(tmp_path / "runs.db", clock=clock) as store:
        assert store.list_runs() == []
        ids = [store.start_run(f"scenario{i}", MISSION_COLUMNS, {"i": i}) for i in range(3)]
        for n_batches, run_id in zip((2, 0, 1), ids, strict=True):
            for b in range(n_batches):
                store.append_rows(run_id, mission_rows(BATCH, first=b * BATCH))
        store.finish_run(ids[0], "stopped", {})
        runs = store.list_runs()

    assert [r.id for r in runs] == ids[::-1]
    assert [r.scenario for r in runs] == ["scenario2", "scenario1", "scenario0"]
    assert [r.n_rows for r in runs] == [BATCH, 0, 2 * BATCH]
    assert [r.status for r in runs] == ["running", "running", "stopped"]
    assert [r.meta for r in runs] == [{"i": 2}, {"i": 1}, {"i": 0}]
    assert runs[-1].started_at == "2026-05-01T12:00:00.000+00:00"
    assert runs[0].started_at == "2026-05-01T12:00:02.000+00:00"


@pytest.mark.parametrize("bad", [math.nan, math.inf, -math.inf])
def test_non_finite_rows_are_refused_and_nothing_is_written(store: RunStore, bad: float) -> None:
    run_id = store.start_run("path1", MISSION_COLUMNS, {})
    good = mission_rows(BATCH)
    store.append_rows(run_id, good)
    rows = mission_rows(BATCH, first=BATCH)
    rows[BATCH - 1, 5] = bad
    with pytest.raises(RunStoreError, match="finite"):
        store.append_rows(run_id, rows)
    assert store.get_run(run_id).n_rows == BATCH
    assert same_bits(store.rows(run_id)[1], good)
    store.append_rows(run_id, mission_rows(BATCH, first=BATCH))  # the run goes on
    assert store.get_run(run_id).n_rows == 2 * BATCH


@pytest.mark.parametrize("shape", [(BATCH, len(MISSION_COLUMNS) - 1), (len(MISSION_COLUMNS),)])
def test_rows_of_the_wrong_shape_are_refused(store: RunStore, shape: tuple[int, ...]) -> None:
    run_id = store.start_run("path1", MISSION_COLUMNS, {})
    with pytest.raises(RunStoreError, match="shape"):
        store.append_rows(run_id, np.zeros(shape))
    assert store.get_run(run_id).n_rows == 0


def test_json_that_cannot_be_stored_is_refused(store: RunStore) -> None:
    with pytest.raises(RunStoreError, match="meta"):
        store.start_run("path1", MISSION_COLUMNS, {"speed": math.nan})
    assert store.list_runs() == []
    run_id = store.start_run("path1", MISSION_COLUMNS, {})
    with pytest.raises(RunStoreError, match="metrics"):
        store.finish_run(run_id, "done", {"rms": math.inf})
    with pytest.raises(RunStoreError, match="metrics"):
        store.finish_run(run_id, "done", {"when": object()})
    assert store.get_run(run_id).status == "running"


def test_bad_runs_and_statuses_are_refused(store: RunStore) -> None:
    with pytest.raises(RunStoreError, match="unique"):
        store.start_run("path1", ("t", "x", "t"), {})
    with pytest.raises(RunStoreError, match="column"):
        store.start_run("path1", (), {})
    run_id = store.start_run("path1", MISSION_COLUMNS, {})
    with pytest.raises(RunStoreError, match="finishes as"):
        store.finish_run(run_id, "interrupted", {})
    assert store.get_run(run_id).status == "running"


def test_a_missing_run_raises_run_not_found(store: RunStore) -> None:
    store.start_run("path1", MISSION_COLUMNS, {})
    missing = 999
    calls: list[Callable[[], object]] = [
        lambda: store.get_run(missing),
        lambda: store.metrics(missing),
        lambda: store.columns(missing),
        lambda: store.telemetry_csv(missing),
        lambda: store.append_rows(missing, mission_rows(1)),
        lambda: store.finish_run(missing, "done", {}),
    ]
    for call in calls:
        with pytest.raises(RunNotFound, match="999"):
            call()
    with pytest.raises(KeyError):
        store.get_run(missing)


def test_recover_marks_the_runs_of_a_previous_process_interrupted(tmp_path: Path) -> None:
    path = tmp_path / "runs.db"
    with RunStore(path) as first:
        finished = first.start_run("path1", MISSION_COLUMNS, {})
        first.finish_run(finished, "failed", {"failure_reason": "tipped"})
        lost = [first.start_run("path1", MISSION_COLUMNS, {}) for _ in range(2)]
        first.append_rows(lost[0], mission_rows(BATCH))
        assert first.recover() == []  # its own running runs are left alone

    with RunStore(path) as second:
        assert second.recover() == lost
        assert second.recover() == []
        info = second.get_run(lost[0])
        assert info.status == "interrupted"
        assert info.ended_at is not None and info.ended_at >= info.started_at
        assert info.n_rows == BATCH
        assert same_bits(second.rows(lost[0])[1], mission_rows(BATCH))
        assert second.metrics(lost[0]) is None
        assert second.get_run(finished).status == "failed"
        with pytest.raises(RunStoreError, match="interrupted"):
            second.append_rows(lost[1], mission_rows(1))


def test_opening_needs_an_existing_folder_and_a_run_store_file(tmp_path: Path) -> None:
    with pytest.raises(RunStoreError, match="folder"):
        RunStore(tmp_path / "missing" / "runs.db")
    with pytest.raises(RunStoreError, match="file path"):
        RunStore(":memory:")
    garbage = tmp_path / "garbage.db"
    garbage.write_bytes(b"this is not an SQLite database, not even close" * 100)
    with pytest.raises(RunStoreError, match="cannot open"):
        RunStore(garbage)

    path = tmp_path / "runs.db"
    RunStore(path).close()
    with sqlite3.connect(path) as conn:
        conn.execute("UPDATE schema_version SET version = 99")
    conn.close()
    with pytest.raises(RunStoreError, match="version 99"):
        RunStore(path)


def test_a_closed_store_refuses_work(tmp_path: Path) -> None:
    store = RunStore(tmp_path / "runs.db")
    store.close()
    with pytest.raises(RunStoreError, match="closed"):
        store.start_run("path1", MISSION_COLUMNS, {})
    with pytest.raises(RunStoreError, match="closed"):
        store.list_runs()


CRASH_CHILD = """
import sys
import numpy as np
from server.store.run_store import RunStore

store = RunStore(sys.argv[1])
run_id = store.start_run("crash", ["t", "a", "b"], {"child": True})
print(run_id, flush=True)
for i in range(20000):
    t = np.arange(i * 25, (i + 1) * 25, dtype=np.float64)
    store.append_rows(run_id, np.column_stack([t, 0.5 * t, -t]))
    print(i + 1, flush=True)
"""


@pytest.mark.skipif(not hasattr(signal, "SIGKILL"), reason="needs SIGKILL")
def test_a_killed_writer_loses_no_committed_batch(tmp_path: Path) -> None:
    path = tmp_path / "runs.db"
    env = {
        **os.environ,
        "PYTHONPATH": os.pathsep.join([str(ROOT), os.environ.get("PYTHONPATH", "")]),
    }
    with (
        (tmp_path / "child.err").open("w") as err,
        subprocess.Popen(
            [sys.executable, "-c", CRASH_CHILD, str(path)],
            stdout=subprocess.PIPE,
            stderr=err,
            text=True,
            cwd=ROOT,
            env=env,
        ) as child,
    ):
        watchdog = threading.Timer(60.0, child.kill)
        watchdog.start()
        try:
            assert child.stdout is not None
            run_id = int(child.stdout.readline() or "-1")
            seen = 0
            while seen < 40:
                line = child.stdout.readline()
                assert line, (tmp_path / "child.err").read_text()
                seen = int(line)
            child.send_signal(signal.SIGKILL)  # mid-way: the child is busy appending
            printed = [int(line) for line in child.stdout.read().split()]
            child.wait()
        finally:
            watchdog.cancel()
    assert child.returncode == -signal.SIGKILL
    committed = printed[-1] if printed else seen
    assert committed < 20000, "the child finished before it was killed"

    with RunStore(path) as store:
        assert store.integrity_ok()
        assert store.get_run(run_id).status == "running"
        assert store.recover() == [run_id]
        info = store.get_run(run_id)
        n_batches = info.n_rows // BATCH
        # Every printed batch was committed; at most one more committed before its print.
        assert info.n_rows % BATCH == 0
        assert committed <= n_batches <= committed + 1
        t = np.arange(n_batches * BATCH, dtype=np.float64)
        assert same_bits(store.rows(run_id)[1], np.column_stack([t, 0.5 * t, -t]))
        assert info.status == "interrupted"
        assert store.integrity_ok()


def test_readers_see_whole_batches_while_the_writer_appends(store: RunStore) -> None:
    n_batches = 120
    run_id = store.start_run("path1", MISSION_COLUMNS, {})
    expected_t = 0.04 * np.arange(n_batches * BATCH)
    done = threading.Event()
    errors: list[BaseException] = []
    reads = [0, 0]

    def read(slot: int) -> None:
        last = 0
        try:
            while not done.is_set():
                n_listed = store.get_run(run_id).n_rows
                t = store.columns(run_id)["t"]
                assert n_listed >= last and len(t) >= n_listed
                assert len(t) % BATCH == 0
                assert same_bits(t, expected_t[: len(t)])
                assert store.list_runs()[0].n_rows >= len(t)
                last = len(t)
                reads[slot] += 1
        except BaseException as exc:
            errors.append(exc)

    readers = [threading.Thread(target=read, args=(slot,)) for slot in range(2)]
    for reader in readers:
        reader.start()
    try:
        for b in range(n_batches):
            store.append_rows(run_id, mission_rows(BATCH, first=b * BATCH))
            time.sleep(0.002)
    finally:
        done.set()
        for reader in readers:
            reader.join()
    assert errors == []
    assert min(reads) > 0
    assert store.get_run(run_id).n_rows == n_batches * BATCH
    assert store.integrity_ok()


def test_finishing_a_run_may_update_its_description(store: RunStore) -> None:
    meta = {"path": [[0.0, 0.0], [1.0, 0.0]], "path_origin": {"kind": "scenario"}, "speed": 0.3}
    kept = store.start_run("path1", MISSION_COLUMNS, meta)
    changed = store.start_run("path1", MISSION_COLUMNS, meta)
    store.finish_run(kept, "done", {})
    update = {"path": [[5.0, 5.0], [6.0, 5.0]], "path_origin": {"kind": "sent"}, "path_changes": 1}
    store.finish_run(changed, "stopped", {}, update)
    assert store.get_run(kept).meta == meta
    assert store.get_run(changed).meta == {**meta, **update}
    with pytest.raises(RunStoreError):  # an ended run keeps its description
        store.finish_run(changed, "done", {}, {"path": []})
    assert store.get_run(changed).meta == {**meta, **update}
