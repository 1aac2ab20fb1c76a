"""Campaign specs: a TOML file (or the same structure as JSON) → a validated ``CampaignSpec``.

::

    name = "pickup-robustness"
    scenario = "path1"            # a scenario name, or a file (relative to the spec's folder)
    runs = 200                    # random draws (per grid cell: a grid multiplies)
    seed = 7                      # the whole campaign is reproducible from it
    mission = "drive_and_pick"    # or "drive"
    run_timeout_s = 600           # wall-clock limit of one run [s]
    [vary."drive.speed_mps"]
    uniform = [0.3, 0.6]          # also normal = [mean, sd] (clipped to the key's range),
                                  # choice = [...], grid = [...]
    [vary."sample.x_m,sample.y_m"]
    disc = [72.3, 30.47, 0.5]     # a point uniform over a disc: centre x, y and radius

Every varied key is one of the scenario's dotted keys (or ``terrain.seed``), and every value
it can take is checked by the scenario's own rules before anything runs: a refusal is a
``SpecError`` whose ``field`` names the entry (``runs``, ``vary.sample.x_m.uniform``).
"""

from __future__ import annotations

import json
import math
import re
import tomllib
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from server.campaign.overrides import (
    check_text,
    key_kind,
    key_range,
    scenario_reference,
    scenario_source,
    scenario_with,
)
from server.config.scenario_loader import ScenarioError
from server.config.scenario_schema import MISSION_KINDS

DISTRIBUTIONS = ("uniform", "normal", "choice", "grid", "disc")
MAX_RUNS = 100_000
"""The most runs one campaign may have (runs × grid cells)."""
MAX_VALUES = 1000
"""The most values one ``choice`` or ``grid`` may list."""
MAX_TIMEOUT_S = 86_400.0
_NAME = re.compile(r"[A-Za-z0-9][A-Za-z0-9_.-]{0,99}")
_FIELDS = ("name", "scenario", "runs", "seed", "mission", "run_timeout_s", "vary")


class SpecError(ValueError):
    """A campaign spec that cannot run; ``field`` is the dotted name of the entry."""

    def __init__(self, message: str, field: str | None) -> None:
        super().__init__(message)
        self.message = message
        self.field = field


@dataclass(frozen=True)
class Vary:
    """How one key varies: ``kind`` is one of DISTRIBUTIONS; ``values`` its numbers/words."""

    key: str
    kind: str
    values: tuple[Any, ...]
    value_kind: str
    """``number``, ``integer`` or ``text`` (the key's)."""
    lo: float = -math.inf
    hi: float = math.inf
    """The key's allowed range (a normal draw is clipped to it)."""

    @property
    def keys(self) -> tuple[str, ...]:
        """The scenario keys this entry sets (two for a ``disc``: ``"x_key,y_key"``)."""
        return tuple(self.key.split(","))


@dataclass(frozen=True)
class CampaignSpec:
    """A validated campaign."""

    name: str
    scenario: str
    scenario_file: Path
    runs: int
    seed: int
    mission: str = "drive_and_pick"
    run_timeout_s: float = 600.0
    vary: tuple[Vary, ...] = field(default=())

    @property
    def grid(self) -> tuple[Vary, ...]:
        """The grid keys, in the spec's order."""
        return tuple(v for v in self.vary if v.kind == "grid")

    @property
    def cells(self) -> int:
        """Number of grid cells (1 without a grid)."""
        return math.prod(len(v.values) for v in self.grid)

    @property
    def varied_keys(self) -> list[str]:
        """Every scenario key the campaign varies (its table's columns)."""
        return [k for v in self.vary for k in v.keys]

    @property
    def total_runs(self) -> int:
        """Runs × grid cells."""
        return self.runs * self.cells

    def to_json(self) -> dict[str, Any]:
        """The spec as plain JSON (what the API takes; ``parse_spec`` reads it back)."""
        return {
            "name": self.name,
            "scenario": scenario_reference(self.scenario, self.scenario_file),
            "runs": self.runs,
            "seed": self.seed,
            "mission": self.mission,
            "run_timeout_s": self.run_timeout_s,
            "vary": {v.key: {v.kind: list(v.values)} for v in self.vary},
        }


def load_spec(path: Path) -> CampaignSpec:
    """Read and validate a spec file (TOML, or JSON by its ``.json`` suffix). Messages do
    not repeat the file's name: the caller names it."""
    try:
        text = path.read_text(encoding="utf-8")
    except OSError as err:
        raise SpecError(f"cannot read: {err.strerror}", "spec") from None
    try:
        doc = json.loads(text) if path.suffix == ".json" else tomllib.loads(text)
    except (ValueError, UnicodeDecodeError) as err:
        raise SpecError(f"not valid TOML/JSON: {err}", "spec") from None
    if not isinstance(doc, dict):
        raise SpecError("expected a table", "spec")
    return parse_spec(doc, base=path.resolve().parent)


def parse_spec(doc: Mapping[str, Any], base: Path | None = None) -> CampaignSpec:
    """Validate a parsed spec; a relative scenario file is looked up in ``base`` first."""
    for key in doc:
        if key not in _FIELDS:
            raise SpecError(f"{key}: unknown field (known: {', '.join(_FIELDS)})", str(key))
    required = ("name", "scenario", "runs", "seed")
    for key in required:
        if key not in doc:
            raise SpecError(f"{key}: missing (a spec needs {', '.join(required)})", key)
    name = _text(doc, "name")
    if not _NAME.fullmatch(name):
        raise SpecError("name: 1-100 letters, digits, '_', '-' or '.'", "name")
    scenario = _text(doc, "scenario")
    runs = _integer(doc, "runs", 1, MAX_RUNS)
    seed = _integer(doc, "seed", 0, 2**63 - 1)
    mission = doc.get("mission", "drive_and_pick")
    if mission not in MISSION_KINDS:
        raise SpecError(f"mission: expected one of {', '.join(MISSION_KINDS)}", "mission")
    timeout = _number(doc.get("run_timeout_s", 600.0), "run_timeout_s")
    if not 0 < timeout <= MAX_TIMEOUT_S:
        raise SpecError(f"run_timeout_s: must be in (0, {MAX_TIMEOUT_S:g}] s", "run_timeout_s")
    try:
        source = scenario_source(scenario, base)
        scenario_with(source, {"mission.kind": mission})
    except ScenarioError as err:
        raise SpecError(f"scenario: {err.message}", "scenario") from None
    vary_doc = doc.get("vary", {})
    if not isinstance(vary_doc, Mapping):
        raise SpecError("vary: expected a table of keys", "vary")
    vary = tuple(_vary(str(k), v, source, mission) for k, v in vary_doc.items())
    spec = CampaignSpec(name, scenario, source, runs, seed, mission, timeout, vary)
    if spec.total_runs > MAX_RUNS:
        raise SpecError(f"runs: runs × grid cells = {spec.total_runs} > {MAX_RUNS}", "runs")
    return spec


def _vary(key: str, table: object, source: Path, mission: str) -> Vary:
    """One ``[vary."key"]`` entry, each value it can take checked by the scenario's rules."""
    where = f"vary.{key}"
    if not isinstance(table, Mapping) or len(table) != 1:
        raise SpecError(f"{where}: expected exactly one of {', '.join(DISTRIBUTIONS)}", where)
    ((kind, raw),) = table.items()
    where = f"{where}.{kind}"
    if kind not in DISTRIBUTIONS:
        raise SpecError(f"{where}: unknown distribution (use {', '.join(DISTRIBUTIONS)})", where)
    if kind == "disc" or "," in key:
        return _disc(key, kind, raw, source, mission)
    try:
        value_kind = key_kind(key)
    except ScenarioError as err:
        raise SpecError(f"vary.{key}: {err.message}", f"vary.{key}") from None
    if not isinstance(raw, Sequence) or isinstance(raw, str):
        raise SpecError(f"{where}: expected a list", where)
    values = list(raw)
    if kind in ("uniform", "normal"):
        if value_kind == "text":
            raise SpecError(f"{where}: {key} takes words: use choice or grid", where)
        if len(values) != 2:
            what = "[lo, hi]" if kind == "uniform" else "[mean, sd]"
            raise SpecError(f"{where}: expected {what}", where)
        a, b = (_number(v, where) for v in values)
        if kind == "uniform" and a > b:
            raise SpecError(f"{where}: lo {a:g} > hi {b:g}", where)
        if kind == "normal" and b < 0:
            raise SpecError(f"{where}: the standard deviation {b:g} is negative", where)
        checked: list[Any] = [a, b] if kind == "uniform" else [a]
        numbers: tuple[Any, ...] = (a, b)
    else:
        if not values:
            raise SpecError(f"{where}: empty: give at least one value", where)
        if len(values) > MAX_VALUES:
            raise SpecError(f"{where}: more than {MAX_VALUES} values", where)
        if value_kind == "text":
            numbers = tuple(values)
        else:
            numbers = tuple(_number(v, where) for v in values)
            if value_kind == "integer" and any(v != round(v) for v in numbers):
                raise SpecError(f"{where}: {key} takes integers", where)
        checked = list(dict.fromkeys(numbers))
        if value_kind != "text":  # every value in range; the scenario's rules at both ends
            outside = [v for v in checked if not key_range(key)[0] <= v <= key_range(key)[1]]
            checked = [*outside[:1], min(checked), max(checked)]
    lo, hi = (-math.inf, math.inf) if value_kind == "text" else key_range(key)
    for v in checked:
        _check_value(key, v, value_kind, lo, hi, source, mission, where)
    return Vary(key, kind, numbers, value_kind, lo, hi)


def _disc(key: str, kind: str, raw: object, source: Path, mission: str) -> Vary:
    """``[vary."x_key,y_key"] disc = [centre_x, centre_y, radius]``: a point uniform over a
    disc; each key's extremes (centre ± radius) checked by the scenario's rules."""
    where = f"vary.{key}.{kind}"
    keys = key.split(",")
    if kind != "disc" or len(keys) != 2:
        raise SpecError(f'{where}: two keys "x_key,y_key" go with disc only', where)
    if not isinstance(raw, Sequence) or isinstance(raw, str) or len(raw) != 3:
        raise SpecError(f"{where}: expected [centre_x, centre_y, radius]", where)
    cx, cy, radius = (_number(v, where) for v in raw)
    if radius < 0:
        raise SpecError(f"{where}: the radius {radius:g} is negative", where)
    for k, c in zip(keys, (cx, cy), strict=True):
        try:
            value_kind = key_kind(k)
        except ScenarioError as err:
            raise SpecError(f"vary.{key}: {err.message}", f"vary.{key}") from None
        if value_kind != "number":
            raise SpecError(f"{where}: {k} is not a continuous number", where)
        lo, hi = key_range(k)
        for v in (c - radius, c + radius):
            _check_value(k, v, value_kind, lo, hi, source, mission, where)
    return Vary(key, kind, (cx, cy, radius), "number")


def _check_value(
    key: str,
    value: Any,
    value_kind: str,
    lo: float,
    hi: float,
    source: Path,
    mission: str,
    where: str,
) -> None:
    """Refuse ``value`` for ``key`` unless the scenario accepts it."""
    try:
        if value_kind == "text":
            check_text(key, value)
        elif not lo <= value <= hi:
            raise ScenarioError(f"{key}: {value:g} is outside [{lo:g}, {hi:g}]", key)
        if key == "terrain.seed" or key.startswith("test."):
            return
        scenario_with(source, {"mission.kind": mission, key: _typed(value, value_kind)})
    except ScenarioError as err:
        raise SpecError(f"{where}: {err.message}", where) from None


def _typed(value: Any, value_kind: str) -> Any:
    return round(value) if value_kind == "integer" else value


def _text(doc: Mapping[str, Any], key: str) -> str:
    value = doc[key]
    if not isinstance(value, str) or not value.strip():
        raise SpecError(f"{key}: expected a non-empty string", key)
    return value


def _integer(doc: Mapping[str, Any], key: str, lo: int, hi: int) -> int:
    value = doc[key]
    if isinstance(value, bool) or not isinstance(value, int):
        raise SpecError(f"{key}: expected an integer", key)
    if not lo <= value <= hi:
        raise SpecError(f"{key}: {value} is outside [{lo}, {hi}]", key)
    return value


def _number(value: object, where: str) -> float:
    if isinstance(value, bool) or not isinstance(value, int | float):
        raise SpecError(f"{where}: expected numbers", where)
    if not math.isfinite(value):
        raise SpecError(f"{where}: must be finite, got {value}", where)
    return float(value)
