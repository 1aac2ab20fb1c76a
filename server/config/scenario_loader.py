"""Loading a scenario: ``scenarios/*.toml`` → a frozen, validated ``Scenario``.

The file's schema is ``server.config.scenario_schema``: every key has a type, a default, a
range and a unit on its field. An unknown key, a wrong type, a non-finite or out-of-range
value is refused with a ``ScenarioError`` naming the key by its dotted name
(``drive.speed_mps``). ``scenario_keys`` lists every key; ``load_scenario(name, overrides)``
loads a scenario with some keys replaced, checked by the same rules. Angles are given in
degrees in the files (keys ending ``_deg``) and converted here, the one place that converts
them; everything past this module is SI and radians (``server.config.scenario``).
"""

from __future__ import annotations

import dataclasses
import math
import re
import tomllib
from collections.abc import Mapping
from pathlib import Path
from typing import Any, Final, cast

from pydantic import BaseModel, ValidationError

from server.config.arm_schema import ArmTable, WaypointTable
from server.config.data_dir import DATA_DIR_ENV, data_dir
from server.config.limits_schema import LimitsTable
from server.config.motor_schema import MotorsTable
from server.config.scenario import (
    ChannelLimit,
    DriveSettings,
    LimitSettings,
    MissionSettings,
    Scenario,
    StartPose,
    TerrainSettings,
)
from server.config.scenario_schema import DriveTable, ScenarioFile
from server.config.schema import KeyInfo, describe, dotted_key, explain
from server.control.arm_scheduler import ArmSchedulerConfig
from server.control.arm_settings import ArmPose, ArmSettings
from server.control.joint_servo import ArmGains, DriveGains
from server.control.speed_profile import SpeedProfileConfig
from server.sim.gear_motor import DEFAULT_MOTORS, MotorSet
from server.sim.rover_config import PhysicsConfig, RoverDynamics, RoverGeometry

SCENARIO_DIR = data_dir() / "scenarios"
"""The scenarios shipped with the project (``ROVERTWIN_DATA_DIR`` moves them, see data_dir)."""

DEFAULT_TERRAIN = SCENARIO_DIR / "terrain" / "mars_yard.stl"
"""The terrain of a scenario without ``terrain.file``."""


class ScenarioError(ValueError):
    """A scenario that cannot be used; ``key`` is the dotted name of the offending entry."""

    def __init__(self, message: str, key: str | None = None) -> None:
        super().__init__(message)
        self.message = message
        self.key = key


_KEYS = describe(ScenarioFile)

_DEGREE_UNITS = {"_degps2": "_radps2", "_degps": "_radps", "_deg": "_rad"}
"""Degree-based key suffixes in the files and the radian fields they become."""


def scenario_keys() -> dict[str, KeyInfo]:
    """Every key a scenario file may hold, by dotted name, with its kind, range, unit and
    default (angles in degrees, as in the files)."""
    return dict(_KEYS)


def limit_settings(table: LimitsTable) -> LimitSettings:
    """The ``[limits]`` tables as run-time limits (degrees become radians here)."""
    t, s, w, m, c, e = (
        table.tilt,
        table.slip,
        table.wheel_load,
        table.motor_torque,
        table.cross_track,
        table.edge,
    )
    rad = math.radians
    return LimitSettings(
        tilt=ChannelLimit(
            "tilt",
            t.enabled,
            rad(t.warn_deg),
            rad(t.alarm_deg),
            rad(t.hysteresis_deg),
            t.delay_s,
            "above",
            "rad",
        ),
        slip=ChannelLimit(
            "slip", s.enabled, s.warn, s.alarm, s.hysteresis, s.delay_s, "above", "1"
        ),
        slip_min_speed_mps=s.min_speed_mps,
        wheel_load=ChannelLimit(
            "wheel_load",
            w.enabled,
            w.warn_fraction,
            w.alarm_fraction,
            w.hysteresis_fraction,
            w.delay_s,
            "below",
            "1",
        ),
        motor_torque=ChannelLimit(
            "motor_torque",
            m.enabled,
            m.warn_fraction,
            m.alarm_fraction,
            m.hysteresis_fraction,
            m.delay_s,
            "above",
            "1",
        ),
        cross_track=ChannelLimit(
            "cross_track", c.enabled, c.warn_m, c.alarm_m, c.hysteresis_m, c.delay_s, "above", "m"
        ),
        edge=ChannelLimit(
            "edge", e.enabled, e.warn_m, e.alarm_m, e.hysteresis_m, e.delay_s, "below", "m"
        ),
    )


def _radians(value: Any) -> Any:
    return (
        tuple(math.radians(v) for v in value) if isinstance(value, tuple) else math.radians(value)
    )


def _given(table: BaseModel, *skip: str) -> dict[str, Any]:
    """The keys a table was given (the rest keep the owning dataclass's defaults), in
    run-time form: ``name_deg`` → ``name_rad`` in radians."""
    values: dict[str, Any] = {}
    for name in table.model_fields_set - set(skip):
        value = getattr(table, name)
        unit = next((u for u in _DEGREE_UNITS if name.endswith(u)), None)
        if unit is None:
            values[name] = value
        else:
            values[name[: -len(unit)] + _DEGREE_UNITS[unit]] = _radians(value)
    return values


def _pose(table: WaypointTable) -> ArmPose:
    """A waypoint table as an ArmPose, the quaternion normalised."""
    q = table.quat_wxyz
    norm = math.sqrt(sum(v * v for v in q))
    return ArmPose(table.xyz_m, (q[0] / norm, q[1] / norm, q[2] / norm, q[3] / norm))


def _drive(table: DriveTable) -> DriveSettings:
    return DriveSettings(
        speed_mps=table.speed_mps,
        max_speed_mps=table.max_speed_mps,
        lookahead_m=table.lookahead_m,
        alpha_filter_tau_s=table.alpha_filter_tau_s,
        speed_filter_tau_s=table.speed_filter_tau_s,
        goal_radius_m=table.goal_radius_m,
        timeout_s=table.timeout_s,
        profile=SpeedProfileConfig(**_given(table.profile)),
        gains=DriveGains(**_given(table.gains)),
    )


def _arm(table: ArmTable) -> ArmSettings:
    points = table.waypoints
    poses: dict[str, Any] = {n: _pose(getattr(points, n)) for n in points.model_fields_set}
    return ArmSettings(
        **_given(table, "scheduler", "gains", "waypoints"),
        **poses,
        scheduler=ArmSchedulerConfig(**_given(table.scheduler)),
        gains=ArmGains(**_given(table.gains)),
    )


def _motors(table: MotorsTable) -> MotorSet:
    """``[motors.KIND]`` tables over the catalogue sets (checked by ``MotorTable``); a kind
    the scenario changed names the scenario as its source."""
    changed = {
        kind: getattr(table, kind).motor(f"scenario (over {getattr(DEFAULT_MOTORS, kind).source})")
        for kind in table.model_fields_set
    }
    return dataclasses.replace(DEFAULT_MOTORS, **changed)


def _file(base: Path, key: str, name: str) -> Path:
    """A file named relative to the scenario's folder; it must exist."""
    path = (base / name).resolve()
    if not path.is_file():
        raise ScenarioError(f"{key}: file not found: {name}", key)  # as written, its folder too
    return path


def _error(err: ValidationError) -> ScenarioError:
    """The first of pydantic's errors as a ScenarioError naming the dotted key."""
    first = err.errors(include_url=False)[0]
    key, text = dotted_key(first["loc"]), explain(first, _KEYS)
    inner = re.match(r"^(\w+): (.*)$", text) if first["type"] == "value_error" else None
    if inner is not None:  # a check across a table's keys names the key it refuses
        key, text = f"{key}.{inner[1]}" if key else inner[1], inner[2]
    parts = key.rsplit(".", 1)
    if first["type"] == "missing" and len(parts) == 2 and parts[1].isdigit():  # [x, y] for xyz
        key, got = parts[0], first["input"]
        want = _KEYS[key].length if key in _KEYS else None
        text = f"expected {want} values, got {len(got) if isinstance(got, tuple) else got}"
    elif text == "missing" and key in _KEYS:
        about = re.sub(r"\s*\[[^\]]*\]$", "", _KEYS[key].description)
        text = f"missing ({about[:1].lower()}{about[1:]})"
    return ScenarioError(f"{key}: {text}", key)


def _frozen(value: object) -> object:
    """TOML arrays become tuples (the models' lists are immutable)."""
    if isinstance(value, dict):
        return {k: _frozen(v) for k, v in value.items()}
    if isinstance(value, list):
        return tuple(_frozen(v) for v in value)
    return value


def _override(doc: dict[str, Any], overrides: Mapping[str, object]) -> dict[str, Any]:
    """``doc`` with each ``{dotted_key: value}`` set (an unknown key is refused by name)."""
    doc = cast(dict[str, Any], _frozen(doc))
    doc.setdefault("path", {})  # no [path] table: name its missing file
    for key, value in overrides.items():
        if key not in _KEYS:
            raise ScenarioError(f"{key}: unknown key", key)
        *tables, leaf = key.split(".")
        node = doc
        for i, name in enumerate(tables):
            child = node.setdefault(name, {})
            if not isinstance(child, dict):
                where = ".".join(tables[: i + 1])
                raise ScenarioError(f"{where}: expected a table", where)
            node = child
        node[leaf] = _frozen(value)
    return doc


def _build(doc: dict[str, Any], base: Path, stem: str) -> Scenario:
    try:
        file = ScenarioFile.model_validate(doc)
    except ValidationError as err:
        raise _error(err) from None
    terrain = file.terrain
    return Scenario(
        name=stem if file.name is None else file.name,
        description=file.description,
        path_file=_file(base, "path.file", file.path.file),
        start=StartPose(
            file.start.x_m,
            file.start.y_m,
            None if file.start.yaw_deg is None else math.radians(file.start.yaw_deg),
        ),
        drive=_drive(file.drive),
        terrain=TerrainSettings(
            DEFAULT_TERRAIN if terrain.file is None else _file(base, "terrain.file", terrain.file),
            terrain.grid_spacing_m,
        ),
        rover=RoverGeometry(**_given(file.rover)),
        dynamics=RoverDynamics(**_given(file.dynamics)),
        physics=PhysicsConfig(**_given(file.physics)),
        arm=_arm(file.arm),
        motors=_motors(file.motors),
        sample_xy=(file.sample.x_m, file.sample.y_m),
        mission=MissionSettings(file.mission.kind),
        limits=limit_settings(file.limits),
    )


MAX_SCENARIO_BYTES: Final = 2**20
"""Largest scenario file read [bytes] (the shipped ones are about 3 KB)."""


def scenario_file(name_or_path: str | Path) -> Path:
    """The file of a scenario name (``path1`` → ``scenarios/path1.toml``) or file path."""
    path = Path(name_or_path)
    if path.suffix != ".toml" and not path.exists():
        path = SCENARIO_DIR / f"{name_or_path}.toml"
    if path.is_file():
        return path
    if not SCENARIO_DIR.is_dir():
        raise ScenarioError(
            f"scenario not found: {name_or_path} (no scenarios folder at {SCENARIO_DIR}; "
            f"set {DATA_DIR_ENV} to the folder that holds scenarios/)",
            "scenario",
        )
    known = ", ".join(scenario_names())
    raise ScenarioError(f"scenario not found: {name_or_path} (known: {known})", "scenario")


def load_scenario(
    name_or_path: str | Path, overrides: Mapping[str, object] | None = None
) -> Scenario:
    """Load a scenario by name (``path1`` → ``scenarios/path1.toml``) or by file path.

    ``overrides`` maps dotted keys (``drive.speed_mps``, see ``scenario_keys``) to values
    that replace the file's, checked like the file's (degrees for ``_deg`` keys, lists for
    list keys); a bad one is a ScenarioError naming it.
    """
    path = scenario_file(name_or_path)
    try:
        size = path.stat().st_size
        if size > MAX_SCENARIO_BYTES:
            raise ScenarioError(
                f"{path.name}: is {size} bytes; a scenario may be at most {MAX_SCENARIO_BYTES}",
                "scenario",
            )
        doc = tomllib.loads(path.read_text(encoding="utf-8"))
    except (tomllib.TOMLDecodeError, UnicodeDecodeError) as err:
        raise ScenarioError(f"{path.name}: not valid TOML: {err}", "scenario") from None
    except RecursionError:  # tomllib recurses once per level of nested arrays/tables
        raise ScenarioError(
            f"{path.name}: nested too deeply to be a scenario", "scenario"
        ) from None
    except OSError as err:
        raise ScenarioError(
            f"{path.name}: cannot be read ({err.strerror or err})", "scenario"
        ) from None
    doc = _override(doc, overrides or {})
    scenario = _build(doc, path.resolve().parent, path.stem)
    return dataclasses.replace(scenario, source=path.resolve())


def scenario_names() -> list[str]:
    """Names of the scenarios shipped in ``scenarios/``."""
    return sorted(p.stem for p in SCENARIO_DIR.glob("*.toml"))
