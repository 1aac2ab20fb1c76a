"""How a stored run is named to people: what it drove, how long it took, why it failed, and
the file names of its downloads (run id and start date inside)."""

from __future__ import annotations

from datetime import UTC, datetime

from server.store.run_store import RunInfo, RunNotFound, RunStore

INTERRUPTED_REASON = "interrupted: the server stopped while the mission ran"


def _points(meta: dict[str, object]) -> int:
    path = meta.get("path")
    return len(path) if isinstance(path, list) else 0


def run_label(info: RunInfo) -> tuple[str, str | None]:
    """The run's label and its path origin's kind (None for runs stored without one).

    A run during which new paths were set names where it started and the path it ended on
    (the one its metrics and replay use): ``scenario path1, then sent path (2 points)``."""
    origin = info.meta.get("path_origin")
    label, kind = _origin_label(origin, info.scenario, _points(info.meta))
    changes = info.meta.get("path_changes")
    first = info.meta.get("first_path_origin")
    if isinstance(changes, int) and changes > 0 and isinstance(first, dict):
        started, _ = _origin_label(first, info.scenario, None)
        more = "" if changes == 1 else f"{changes} more paths, last "
        label = f"{started}, then {more}{label}"
    return label, kind


def _origin_label(origin: object, scenario: str, points: int | None) -> tuple[str, str | None]:
    """(words, kind) of one path origin, as ``run_label``; ``points`` shown when known."""
    kind = origin.get("kind") if isinstance(origin, dict) else None
    name = origin.get("name") if isinstance(origin, dict) else None
    count = "" if points is None else f" ({points} points)"
    if kind == "file":
        shown = f" {name}" if isinstance(name, str) and name else ""
        return f"uploaded path{shown}{count}", kind
    if kind == "drawn":
        return f"drawn path{count}", kind
    if kind == "sent":
        return f"sent path{count}", kind
    return f"scenario {scenario}", kind if kind == "scenario" else None


def _moment(text: str | None) -> datetime | None:
    if text is None:
        return None
    try:
        moment = datetime.fromisoformat(text)
    except ValueError:
        return None
    return moment if moment.tzinfo is not None else moment.replace(tzinfo=UTC)


def duration_s(info: RunInfo, now: datetime | None = None) -> float | None:
    """Wall time from the run's start to its end, or to ``now`` while it runs [s]."""
    start = _moment(info.started_at)
    end = _moment(info.ended_at)
    if end is None and info.status == "running":
        end = now or datetime.now(UTC)
    if start is None or end is None:
        return None
    return max((end - start).total_seconds(), 0.0)


def failure_reason(store: RunStore, info: RunInfo) -> str | None:
    """Why a failed run failed (from its metrics), or that an interrupted run was cut off."""
    if info.status == "interrupted":
        return INTERRUPTED_REASON
    if info.status != "failed":
        return None
    try:
        metrics = store.metrics(info.id)
    except RunNotFound:
        return None
    reason = metrics.get("failure_reason") if metrics else None
    return reason if isinstance(reason, str) else None


def run_facts(store: RunStore, info: RunInfo) -> dict[str, object]:
    """The list's extra fields of one run: label, path origin, duration, failure reason."""
    label, kind = run_label(info)
    return {
        "label": label,
        "path_origin": kind,
        "duration_s": duration_s(info),
        "failure_reason": failure_reason(store, info),
    }


def download_name(info: RunInfo, suffix: str) -> str:
    """``run-12-20261218-0954Z.csv``: the run's id and its start (UTC) in the file name."""
    start = _moment(info.started_at)
    stamp = f"-{start.astimezone(UTC):%Y%m%d-%H%M%S}Z" if start is not None else ""
    return f"run-{info.id}{stamp}.{suffix}"
