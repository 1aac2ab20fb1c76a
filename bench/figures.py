"""The suite's table: which figure comes from which script's JSON, its unit and target.

Each row is computed from the figures one script wrote (``bench.results``); a script that
is not in the tree, was not run, failed, or did not write the key gives a row saying so
instead of a value. Targets come from the project's acceptance lists (README, Performance).
"""

from __future__ import annotations

import operator
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Final, Literal

Figures = Mapping[str, float]
Status = Literal["ok", "missing", "not run", "failed"]


@dataclass(frozen=True)
class Outcome:
    """What running one script gave: its status and the figures it wrote."""

    status: Status
    figures: Figures
    detail: str = ""
    """Why there are no figures (``exit 1``), for the table."""


@dataclass(frozen=True)
class Target:
    """A bound the figure should meet: ``>= 20`` or ``<= 50``."""

    op: Literal[">=", "<="]
    bound: float

    def met(self, value: float) -> bool:
        compare = operator.ge if self.op == ">=" else operator.le
        return bool(compare(value, self.bound))

    def __str__(self) -> str:
        return f"{'≥' if self.op == '>=' else '≤'} {self.bound:g}"


@dataclass(frozen=True)
class Figure:
    """One row of the table."""

    label: str
    script: str
    unit: str
    compute: Callable[[Figures], float | None]
    target: Target | None = None
    digits: int = 1


@dataclass(frozen=True)
class Row:
    """A figure's row as printed: the value text, and whether its target was met."""

    label: str
    value: str
    unit: str
    target: str
    met: bool | None
    script: str
    number: float | None


def key(name: str) -> Callable[[Figures], float | None]:
    """The figure of that key, None when absent."""
    return lambda figures: figures.get(name)


def per_client_cost(figures: Figures) -> float | None:
    """Server CPU per browser client [cores]: (cores with 5 clients − with none) / 5."""
    c0 = figures.get("server_cpu_cores_0_clients")
    c5 = figures.get("server_cpu_cores_5_clients")
    return None if c0 is None or c5 is None else (c5 - c0) / 5.0


FIGURES: Final[tuple[Figure, ...]] = (
    Figure(
        "headless real-time factor, path 1 drive",
        "headless_speed",
        "×",
        key("path1_drive_rtf_ratio"),
        Target(">=", 20.0),
    ),
    Figure(
        "headless real-time factor, path 2 drive",
        "headless_speed",
        "×",
        key("path2_drive_rtf_ratio"),
    ),
    Figure(
        "headless real-time factor, path 1 whole mission",
        "headless_speed",
        "×",
        key("path1_mission_rtf_ratio"),
        Target(">=", 15.0),
    ),
    Figure(
        "control loop / bare mj_step, path 1 drive",
        "headless_speed",
        "ratio",
        key("path1_drive_loop_over_physics_ratio"),
        Target("<=", 1.10),
        digits=3,
    ),
    Figure(
        "control loop / bare mj_step, path 1 whole mission",
        "headless_speed",
        "ratio",
        key("path1_mission_loop_over_physics_ratio"),
        Target("<=", 1.10),
        digits=3,
    ),
    Figure(
        "IK median time per waypoint",
        "pickup",
        "ms",
        key("ik_median_ms"),
        Target("<=", 5.0),
        digits=2,
    ),
    Figure("pickup success rate", "pickup", "%", key("stored_percent"), Target(">=", 98.0)),
    Figure(
        "pickup missions run",
        "pickup",
        "missions",
        lambda f: (
            None
            if "path1_runs_count" not in f
            else f["path1_runs_count"] + f.get("path2_runs_count", 0.0)
        ),
        digits=0,
    ),
    Figure("API GET /api/state p50 under load", "api_load", "ms", key("latency_p50_ms")),
    Figure(
        "API GET /api/state p99 under load",
        "api_load",
        "ms",
        key("latency_p99_ms"),
        Target("<=", 50.0),
    ),
    Figure(
        "API errors under load",
        "api_load",
        "requests",
        key("errors_count"),
        Target("<=", 0.0),
        digits=0,
    ),
    Figure(
        "real-time factor under API load (min)",
        "api_load",
        "×",
        key("rtf_min_ratio"),
        Target(">=", 0.98),
        digits=3,
    ),
    Figure("server CPU under API load", "api_load", "cores", key("server_cpu_cores"), digits=2),
    Figure(
        "streaming: server CPU, 1 browser client",
        "streaming",
        "cores",
        key("server_cpu_cores_1_client"),
        digits=3,
    ),
    Figure(
        "streaming: server CPU, 5 browser clients",
        "streaming",
        "cores",
        key("server_cpu_cores_5_clients"),
        digits=3,
    ),
    Figure(
        "streaming: server CPU per browser client", "streaming", "cores", per_client_cost, digits=3
    ),
    Figure(
        "streaming: real-time factor with 5 clients (min)",
        "streaming",
        "×",
        key("rtf_min_5_clients"),
        Target(">=", 0.98),
        digits=3,
    ),
    Figure(
        ".mat bombs refused (50,000 / 262,144 fields)",
        "upload_load",
        "uploads",
        lambda f: (
            None
            if "uploads_count" not in f
            else f["uploads_count"] - f.get("uploads_refused_count", 0.0)
        ),
        Target("<=", 0.0),
        digits=0,
    ),
    Figure(
        "server CPU per .mat bomb upload (max)",
        "upload_load",
        "s",
        key("cpu_per_upload_max_s"),
        Target("<=", 1.0),
        digits=3,
    ),
    Figure(
        "real-time factor over .mat bomb uploads",
        "upload_load",
        "×",
        key("rtf_over_uploads_ratio"),
        Target(">=", 0.95),
        digits=3,
    ),
    Figure(
        "campaign speed-up, 2 local workers over 1",
        "campaign",
        "×",
        key("campaign_speedup_ratio"),
        Target(">=", 1.7),
        digits=2,
    ),
    Figure(
        "campaign engine overhead per run",
        "campaign",
        "% of a run",
        key("campaign_overhead_percent"),
        Target("<=", 5.0),
    ),
    Figure(
        "live twin real-time factor beside a 1-worker campaign",
        "campaign",
        "×",
        key("live_twin_rtf_beside_campaign_ratio"),
        Target(">=", 0.95),
        digits=3,
    ),
)
"""The table's rows, in order."""


def row_of(figure: Figure, outcome: Outcome | None) -> Row:
    """The row of ``figure`` given its script's outcome (None: the script was not run)."""

    def empty(text: str) -> Row:
        target = str(figure.target) if figure.target else ""
        return Row(figure.label, text, figure.unit, target, None, figure.script, None)

    if outcome is None or outcome.status == "not run":
        return empty("not run")
    if outcome.status == "missing":
        return empty(f"not available (bench/{figure.script}.py missing)")
    value = figure.compute(outcome.figures)
    if value is None:
        if outcome.status == "failed":
            return empty(f"failed ({outcome.detail})" if outcome.detail else "failed")
        return empty("not measured")
    met = figure.target.met(value) if figure.target else None
    text = f"{value:.{figure.digits}f}"
    target = str(figure.target) if figure.target else ""
    return Row(figure.label, text, figure.unit, target, met, figure.script, value)


def rows_of(outcomes: Mapping[str, Outcome]) -> list[Row]:
    """Every row of the table from the scripts' outcomes (by script name)."""
    return [row_of(f, outcomes.get(f.script)) for f in FIGURES]


def render_text(rows: list[Row]) -> str:
    """The table for a terminal: figure, value, unit, target, met."""
    head = ("figure", "value", "unit", "target", "met")
    cells = [(r.label, r.value, r.unit, r.target, _mark(r.met)) for r in rows]
    widths = [max(len(c[i]) for c in [head, *cells]) for i in range(4)]
    lines = []
    for c in [head, *cells]:
        lines.append(
            f"{c[0]:<{widths[0]}}  {c[1]:<{widths[1]}}  {c[2]:<{widths[2]}}  "
            f"{c[3]:<{widths[3]}}  {c[4]}".rstrip()
        )
    lines.insert(1, "-" * len(lines[0]))
    return "\n".join(lines)


def render_markdown(rows: list[Row]) -> str:
    """The table in Markdown: figure, value, unit, target, met, script."""
    lines = ["| figure | value | unit | target | met | from |", "|---|---|---|---|---|---|"]
    for r in rows:
        lines.append(
            f"| {r.label} | {r.value} | {r.unit} | {r.target} | {_mark(r.met)} | "
            f"`bench/{r.script}.py` |"
        )
    return "\n".join(lines)


def _mark(met: bool | None) -> str:
    return "" if met is None else ("ok" if met else "MISSED")
