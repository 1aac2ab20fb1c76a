"""Running a campaign: its runs on a Dask cluster (or serially), the results as they arrive.

Without a scheduler address a ``LocalCluster`` of worker processes is started (``workers``,
default: cores − 1, at least 1; one thread each, niced so a live twin keeps its pace) and
stopped at the end. With ``scheduler="tcp://HOST:PORT"`` (or ``ROVERTWIN_DASK_SCHEDULER``)
the runs go to that cluster, and nothing of them executes in this process. ``workers=0``
runs them here, one after another (no isolation: for debugging and for comparisons).

A run that kills its worker process comes back as Dask's ``KilledWorker`` and is recorded
``crashed``; the local cluster is configured to give up on such a run at once
(``distributed.scheduler.allowed-failures = 0``) and to hand each worker one run at a time
(``worker-saturation = 1.0``), so no other run is blamed for it. An external scheduler
should run with the same two settings (compose.yaml sets them).
"""

from __future__ import annotations

import contextlib
import logging
import os
import sys
import threading
import time
import uuid
from collections.abc import Callable, Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from tqdm import tqdm

from server.campaign.draws import plan_runs
from server.campaign.results import ResultsDir
from server.campaign.spec import CampaignSpec
from server.campaign.summary import summarize
from server.campaign.worker import RunTask, execute_run, warm_up
from server.config.setting_types import checked_scheduler_address

SCHEDULER_ENV = "ROVERTWIN_DASK_SCHEDULER"
"""A Dask scheduler's address (``tcp://HOST:PORT``) to run campaigns on."""
WORKER_NICE = 10
"""Niceness of the local workers' runs (the live twin stays at 0)."""
CLUSTER_CONFIG = {
    "distributed.scheduler.allowed-failures": 0,
    "distributed.scheduler.worker-saturation": 1.0,
}
"""Scheduler settings of the local cluster (see the module's docstring)."""
_POLL_S = 0.5
CONNECT_TIMEOUT_S = 30.0
"""How long to try reaching a scheduler before giving up [s]."""


class ClusterError(RuntimeError):
    """The cluster cannot run the campaign (its workers lack this package, …)."""


def default_workers() -> int:
    """Cores − 1, at least 1."""
    return max(1, (os.cpu_count() or 1) - 1)


def scheduler_address(given: str | None) -> str | None:
    """The scheduler to use: ``given``, else ``ROVERTWIN_DASK_SCHEDULER``, else None.

    ClusterError when the address is not ``tcp://HOST:PORT`` (or ``tls://``)."""
    value = given or os.environ.get(SCHEDULER_ENV) or None
    try:
        return checked_scheduler_address(value)
    except ValueError as err:
        source = "--scheduler" if given else SCHEDULER_ENV
        raise ClusterError(f"{source}: {err}") from None


def local_workers(asked: int | None, runs: int) -> int:
    """Worker processes of a local cluster: ``asked`` (default ``default_workers()``), never
    more than the runs to do (a worker without a run would only cost its start-up); 0 runs
    in this process."""
    n = default_workers() if asked is None else asked
    return n if n == 0 else max(1, min(n, runs))


@dataclass
class CampaignOutcome:
    """How a campaign (or this session of it) ended."""

    summary: dict[str, Any]
    records: list[dict[str, Any]]
    cancelled: bool
    executed: int
    """Runs executed in this session (the rest were resumed from the folder)."""


def run_campaign(
    spec: CampaignSpec,
    out_dir: Path,
    *,
    workers: int | None = None,
    scheduler: str | None = None,
    resume: bool = False,
    progress: bool = True,
    cancel: threading.Event | None = None,
    on_record: Callable[[dict[str, Any], list[dict[str, Any]]], None] | None = None,
    figures: bool = True,
) -> CampaignOutcome:
    """Run (or resume) ``spec`` into ``out_dir``; see the module's docstring.

    ``on_record(record, records)`` is called as each run arrives; ``cancel`` (set from
    another thread) stops the campaign: running missions stop, finished ones stay.
    Raises ResultsError (folder) before any run.
    """
    address = scheduler_address(scheduler)  # a bad address refused before the folder is made
    results = ResultsDir(out_dir)
    records = results.check(spec.to_json(), resume=resume)
    done = {int(r["index"]) for r in records}
    todo = [p for p in plan_runs(spec) if p.index not in done]
    token = f"rovertwin-campaign-{uuid.uuid4().hex[:12]}"
    local = address is None
    n_workers = (
        local_workers(workers, len(todo))
        if local
        else (default_workers() if workers is None else workers)
    )
    tasks = [
        RunTask(
            p.index,
            p.seed,
            p.values,
            str(spec.scenario_file),
            spec.mission,
            spec.run_timeout_s,
            cancel_event=None if n_workers == 0 and local else f"{token}-cancel",
            nice=WORKER_NICE if local and n_workers > 0 else None,
        )
        for p in todo
    ]
    varied = spec.varied_keys
    wall0 = time.perf_counter()
    bar = tqdm(
        total=spec.total_runs,
        initial=len(records),
        unit="run",
        desc=spec.name,
        disable=not progress,
        file=sys.stderr,
        dynamic_ncols=True,
    )
    cluster_workers = n_workers if local else 0

    def accept(record: dict[str, Any]) -> None:
        if record.get("status") == "cancelled":
            return  # not finished: a resume runs it again
        records.append(record)
        results.append(record)
        results.write_tables(records)
        ok = sum(1 for r in records if r.get("status") == "succeeded")
        bar.set_postfix(succeeded=ok, refresh=False)
        bar.update(1)
        if on_record is not None:
            on_record(record, records)

    cancelled = opened = False
    engine0 = wall0
    try:
        if local and n_workers == 0:
            warm_up()
            results.open(spec.to_json())
            opened, engine0 = True, time.perf_counter()
            cancelled = _serial(tasks, accept, cancel)
            cluster_workers = 1
        else:
            with _client(address, n_workers) as client:
                cluster_workers = len(client.scheduler_info(n_workers=-1)["workers"])
                try:
                    client.run(warm_up)  # imports on every worker now, not in the first runs
                except Exception as err:  # a worker without this package, or without MuJoCo
                    raise ClusterError(
                        f"the cluster's workers cannot run missions: {type(err).__name__}: {err}"
                    ) from None
                results.open(spec.to_json())
                opened, engine0 = True, time.perf_counter()
                cancelled = _distributed(client, tasks, accept, cancel, token)
    finally:
        bar.close()
        summary: dict[str, Any] = {}
        if opened:  # else the cluster never took a run: the folder is left as it was
            wall = time.perf_counter() - wall0
            summary = summarize(
                records,
                total_runs=spec.total_runs,
                wall_time_s=wall,
                workers=cluster_workers,
                varied=varied,
            )
            summary["executed"] = len(records) - len(done)
            summary["start_up_s"] = engine0 - wall0  # cluster start, workers' imports
            summary["engine_wall_time_s"] = wall - summary["start_up_s"]
            summary["cancelled"] = cancelled
            results.write_tables(records, force=True)
            results.write_summary(summary)
            if figures and records:
                from server.campaign.report import draw_figures

                draw_figures(out_dir, records, spec.to_json())
    return CampaignOutcome(summary, records, cancelled, len(records) - len(done))


def _serial(
    tasks: list[RunTask],
    accept: Callable[[dict[str, Any]], None],
    cancel: threading.Event | None,
) -> bool:
    for task in tasks:
        if cancel is not None and cancel.is_set():
            return True
        accept(execute_run(task))
    return False


@contextlib.contextmanager
def _client(address: str | None, n_workers: int) -> Iterator[Any]:
    """A Dask client: of the cluster at ``address``, or of a new LocalCluster (then closed)."""
    import dask
    from distributed import Client, LocalCluster

    if address is not None:
        with Client(address, timeout=CONNECT_TIMEOUT_S) as client:
            yield client
        return
    with (
        dask.config.set(CLUSTER_CONFIG),
        LocalCluster(
            n_workers=n_workers,
            threads_per_worker=1,
            processes=True,
            dashboard_address="127.0.0.1:0",  # its HTTP routes on a free loopback port
            silence_logs=logging.ERROR,
        ) as cluster,
        Client(cluster) as client,
    ):
        yield client


def _distributed(
    client: Any,
    tasks: list[RunTask],
    accept: Callable[[dict[str, Any]], None],
    cancel: threading.Event | None,
    token: str,
) -> bool:
    """Submit every task; record each as it completes. True if cancelled."""
    from distributed import Event, as_completed
    from distributed.client import FutureCancelledError
    from distributed.scheduler import KilledWorker

    futures = [
        client.submit(execute_run, t, key=f"{token}-run-{t.index}", pure=False) for t in tasks
    ]
    by_key = {f.key: t for f, t in zip(futures, tasks, strict=True)}
    pending = set(futures)
    # One as_completed over all runs, polled without blocking: the cancel flag is seen within
    # a poll, and nothing piles up per poll (``distributed.wait`` with a timeout leaves state
    # behind on every call that times out: ~1.7 MB/s with 400 runs queued).
    completed = as_completed(futures)
    try:
        while pending:
            if cancel is not None and cancel.is_set():
                Event(f"{token}-cancel", client=client).set()
                _drain_cancelled(client, pending, accept, by_key)
                return True
            finished = completed.next_batch(block=False)
            if not finished:
                time.sleep(_POLL_S)
                continue
            for future in finished:
                pending.discard(future)
                task = by_key[future.key]
                try:
                    record = future.result()
                except KilledWorker:
                    record = _lost(task, "crashed", "the worker process died during the run")
                except FutureCancelledError:
                    continue
                except Exception as err:  # shipped back from the worker: a record, not a stop
                    record = _lost(task, "error", f"{type(err).__name__}: {err}")
                accept(record)
                future.release()  # its result leaves the worker's memory
        return False
    finally:
        client.cancel(list(pending), force=True)


def _drain_cancelled(
    client: Any,
    pending: set[Any],
    accept: Callable[[dict[str, Any]], None],
    by_key: dict[str, RunTask],
) -> None:
    """After a cancel: queued runs are dropped; running ones stop within a second or two and
    their records (status ``cancelled`` or finished just in time) are kept."""
    from distributed import wait

    processing = {key for keys in client.processing().values() for key in keys if key in by_key}
    running = [f for f in pending if f.key in processing]
    client.cancel([f for f in pending if f.key not in processing], force=True)
    with contextlib.suppress(TimeoutError):
        wait(running, timeout=30)
    for future in running:
        if future.status == "finished":
            accept(future.result())
        pending.discard(future)


def _lost(task: RunTask, status: str, reason: str) -> dict[str, Any]:
    """The record of a run whose worker did not answer."""
    return {
        "index": task.index,
        "seed": task.seed,
        **task.values,
        "status": status,
        "failure_reason": reason,
        "run_wall_s": None,
        "worker": None,
    }
