"""Scenario files: shipped ones load; every bad entry is refused by its dotted key."""

from __future__ import annotations

import math
from pathlib import Path

import pytest
from pydantic import Field

from server.config.scenario_loader import (
    ScenarioError,
    load_scenario,
    scenario_keys,
    scenario_names,
)
from server.config.scenario_schema import DriveTable
from server.config.schema import KeyInfo, describe

BASE = """
name = "t"
{top}
[path]
file = "{path}"
{path_extra}
"""


def write(tmp_path: Path, extra: str, top: str = "", path_extra: str = "") -> Path:
    path_csv = tmp_path / "p.csv"
    path_csv.write_text("0,0\n5,0\n", encoding="utf-8")
    f = tmp_path / "s.toml"
    text = BASE.format(path=path_csv.name, top=top, path_extra=path_extra) + extra
    f.write_text(text, encoding="utf-8")
    return f


def test_shipped_scenarios_load() -> None:
    assert {"path1", "path2"} <= set(scenario_names())
    for name in ("path1", "path2"):
        s = load_scenario(name)
        assert s.drive.speed_mps == pytest.approx(0.3)
        assert s.drive.lookahead_m == pytest.approx(0.75)
        assert pytest.approx(1.0) == s.rover.L
        assert s.rover.d == pytest.approx(0.8805)
        assert s.rover.max_steer_rad == pytest.approx(math.radians(60))
        assert s.terrain.file.is_file()
        assert s.physics.substeps >= 1


def test_minimal_file_takes_defaults(tmp_path: Path) -> None:
    s = load_scenario(write(tmp_path, ""))
    assert s.name == "t"
    assert s.path_file.name == "p.csv"
    assert s.start.x_m is None


def test_degrees_become_radians(tmp_path: Path) -> None:
    s = load_scenario(write(tmp_path, "[start]\nyaw_deg = 90.0\n[rover]\nmax_steer_deg = 45\n"))
    assert s.start.yaw_rad == pytest.approx(math.pi / 2)
    assert s.rover.max_steer_rad == pytest.approx(math.pi / 4)


@pytest.mark.parametrize(
    ("extra", "key"),
    [
        ("[drive]\nspeed = 0.3\n", "drive.speed"),
        ("[drive]\nspeed_mps = 5.0\n", "drive.speed_mps"),
        ("[drive]\nspeed_mps = -0.1\n", "drive.speed_mps"),
        ("[drive]\nspeed_mps = nan\n", "drive.speed_mps"),
        ("[drive]\nspeed_mps = inf\n", "drive.speed_mps"),
        ("[drive]\nspeed_mps = '0.3'\n", "drive.speed_mps"),
        ("[drive]\nspeed_mps = true\n", "drive.speed_mps"),
        ("[drive]\nspeed_mps = 1.0\nmax_speed_mps = 0.5\n", "drive.speed_mps"),
        ("[drive.gains]\nsteer_kp = -1.0\n", "drive.gains.steer_kp"),
        ("[drive.gains]\nsteer_gain = 1.0\n", "drive.gains.steer_gain"),
        ("[drive.profile]\naccel_mps2 = 0\n", "drive.profile.accel_mps2"),
        ("[rover]\nmax_steer_deg = 95\n", "rover.max_steer_deg"),
        ("[rover]\ngrousers_per_wheel = 24.5\n", "rover.grousers_per_wheel"),
        ("[rover]\nbody_size_m = [1, 2, 3]\n", "rover.body_size_m"),
        ("[physics]\ntimestep_s = 0.003\ncontrol_period_s = 0.02\n", "physics.control_period_s"),
        ("[terrain]\nfile = 'missing.stl'\n", "terrain.file"),
    ],
)
def test_bad_entries_are_named(tmp_path: Path, extra: str, key: str) -> None:
    with pytest.raises(ScenarioError) as err:
        load_scenario(write(tmp_path, extra))
    assert err.value.key is not None
    assert err.value.key.startswith(key)
    assert key in str(err.value)


@pytest.mark.parametrize(
    ("top", "path_extra", "key"),
    [
        ("colour = 'red'", "", "colour"),
        ("drive = 3", "", "drive"),
        ("description = 7", "", "description"),
        ("", "format = 'csv'", "path.format"),
    ],
)
def test_bad_top_level_entries_are_named(
    tmp_path: Path, top: str, path_extra: str, key: str
) -> None:
    with pytest.raises(ScenarioError) as err:
        load_scenario(write(tmp_path, "", top=top, path_extra=path_extra))
    assert err.value.key == key


def test_missing_path_file_is_named(tmp_path: Path) -> None:
    f = tmp_path / "s.toml"
    f.write_text('[path]\nfile = "nope.csv"\n', encoding="utf-8")
    with pytest.raises(ScenarioError, match=r"path\.file"):
        load_scenario(f)


def test_unknown_scenario_lists_known_ones() -> None:
    with pytest.raises(ScenarioError, match="path1"):
        load_scenario("no_such_scenario")


def test_invalid_toml(tmp_path: Path) -> None:
    f = tmp_path / "s.toml"
    f.write_text("[path\n", encoding="utf-8")
    with pytest.raises(ScenarioError, match="not valid TOML"):
        load_scenario(f)


@pytest.mark.parametrize(
    "key",
    [
        "arm.scheduler.tolerance_deg",
        "arm.scheduler.v_max_degps",
        "arm.scheduler.a_max_degps2",
        "arm.scheduler.min_segment_s",
        "arm.scheduler.mode_timeout_s",
        "arm.scheduler.grasp_timeout_s",
        "drive.profile.accel_mps2",
        "drive.profile.decel_mps2",
    ],
)
@pytest.mark.parametrize("bad", [0.0, -1.0, math.nan, math.inf])
def test_scheduler_and_profile_limits_must_be_positive(key: str, bad: float) -> None:
    with pytest.raises(ScenarioError) as err:
        load_scenario("path1", overrides={key: bad})
    assert err.value.key == key and str(err.value).startswith(f"{key}: ")


@pytest.mark.parametrize("key", ["arm.scheduler.v_max_degps", "arm.scheduler.a_max_degps2"])
def test_per_joint_limits_are_checked_each(key: str) -> None:
    with pytest.raises(ScenarioError, match=rf"{key}\.2: -5 is outside \[1, "):
        load_scenario("path1", overrides={key: [10.0, 10.0, -5.0, 10.0, 10.0, 10.0]})
    with pytest.raises(ScenarioError, match=rf"{key}: expected at least 1"):
        load_scenario("path1", overrides={key: []})
    s = load_scenario("path1", overrides={key: [10.0] * 6})
    limit = s.arm.scheduler.v_max_radps if "v_max" in key else s.arm.scheduler.a_max_radps2
    assert limit == pytest.approx((math.radians(10.0),) * 6)


def test_start_delay_must_not_be_negative() -> None:
    with pytest.raises(ScenarioError, match=r"drive\.profile\.start_delay_s: -1 is outside"):
        load_scenario("path1", overrides={"drive.profile.start_delay_s": -1.0})


def test_overrides_replace_the_files_values() -> None:
    base = load_scenario("path1")
    s = load_scenario(
        "path1",
        overrides={
            "drive.speed_mps": 0.5,
            "rover.max_steer_deg": 45,
            "drive.gains.steer_kp": 1200.0,
            "sample.x_m": 70.0,
            "arm.waypoints.home.xyz_m": (-0.8, 0.0, 0.4),
            "arm.waypoints.home.quat_wxyz": [0.9, 0.0, 0.0, 0.0],
        },
    )
    assert s.drive.speed_mps == 0.5 and base.drive.speed_mps == pytest.approx(0.3)
    assert s.rover.max_steer_rad == pytest.approx(math.pi / 4)
    assert s.drive.gains.steer_kp == 1200.0
    assert s.sample_xy == (70.0, base.sample_xy[1] if base.sample_xy else None)
    assert s.arm.home.pos == (-0.8, 0.0, 0.4) and s.arm.home.quat == (1.0, 0.0, 0.0, 0.0)
    assert s.arm.undock == base.arm.undock
    assert s.path_file == base.path_file and s.source == base.source
    assert load_scenario("path1", overrides={}) == base


@pytest.mark.parametrize(
    ("overrides", "message"),
    [
        ({"drive.sped_mps": 0.3}, "drive.sped_mps: unknown key"),
        ({"drive": 0.3}, "drive: unknown key"),
        ({"drive.speed_mps": 5.0}, "drive.speed_mps: 5 is outside [0, 2]"),
        ({"drive.speed_mps": math.nan}, "drive.speed_mps: must be finite, got nan"),
        ({"drive.speed_mps": "fast"}, "drive.speed_mps: expected a number, got 'fast'"),
        (
            {"drive.speed_mps": 1.5},
            "drive.speed_mps: 1.5 m/s exceeds drive.max_speed_mps (1 m/s)",
        ),
        ({"rover.grousers_per_wheel": 24.5}, "rover.grousers_per_wheel: expected an integer"),
        ({"arm.home_seed_deg": [0.0, 400.0]}, "arm.home_seed_deg.1: 400 is outside [-360, 360]"),
        ({"arm.waypoints.home.xyz_m": [0.0, 0.0]}, "arm.waypoints.home.xyz_m: expected 3 values"),
        ({"path.file": "nope.csv"}, "path.file: file not found: nope.csv"),
        ({"path.file": "paths/nope.csv"}, "path.file: file not found: paths/nope.csv"),
    ],
)
def test_bad_overrides_are_refused_like_bad_files(
    overrides: dict[str, object], message: str
) -> None:
    with pytest.raises(ScenarioError) as err:
        load_scenario("path1", overrides=overrides)
    assert str(err.value).startswith(message)
    assert err.value.key == message.split(":")[0]
    assert "Input should" not in str(err.value) and len(str(err.value).splitlines()) == 1


def test_every_key_is_listed_with_its_kind_range_and_unit() -> None:
    keys = scenario_keys()
    assert {"drive.speed_mps", "rover.max_steer_deg", "arm.waypoints.home.quat_wxyz"} <= set(keys)
    speed = keys["drive.speed_mps"]
    assert (speed.kind, speed.range_text, speed.unit, speed.default) == (
        "number",
        "[0, 2]",
        "m/s",
        0.3,
    )
    steer = keys["rover.max_steer_deg"]
    assert (steer.unit, steer.default) == ("deg", pytest.approx(60.0))
    assert keys["rover.grousers_per_wheel"].kind == "integer"
    assert keys["arm.scheduler.v_max_degps"].kind == "number or numbers"
    assert keys["arm.waypoints.home.xyz_m"].length == 3
    assert keys["path.file"].kind == "text"
    assert "rover.body_size_m" not in keys  # not a file key: the geometry's own


def _unbounded(keys: dict[str, KeyInfo]) -> list[str]:
    """Numeric keys without both ends of a range or without a unit."""
    numeric = ("number", "integer", "numbers", "number or numbers")
    return [k for k, i in keys.items() if i.kind in numeric and not (i.bounded and i.unit)]


def test_every_numeric_key_has_a_range_and_a_unit() -> None:
    assert _unbounded(scenario_keys()) == []


def test_a_key_planted_without_a_range_is_caught() -> None:
    class Planted(DriveTable):
        brake_gain: float = Field(1.0, description="A new gain without a range [1]")
        brake_limit_mps2: float = Field(1.0, ge=0.0, description="Only a lower end [m/s²]")
        brake_delay_s: float = Field(0.1, ge=0.0, le=1.0, description="No unit given")

    found = _unbounded(describe(Planted, "drive."))
    assert found == ["drive.brake_gain", "drive.brake_limit_mps2", "drive.brake_delay_s"]


def test_every_default_is_inside_its_range_and_round_trips() -> None:
    keys = scenario_keys()
    base = load_scenario("path1")
    for key, info in keys.items():
        if info.kind in ("number", "integer") and info.default is not None:
            assert info.lo is not None and info.hi is not None
            assert info.lo <= float(info.default) <= info.hi, key  # type: ignore[arg-type]
    defaults = {
        k: i.default for k, i in keys.items() if i.default is not None and k.startswith("drive.")
    }
    assert load_scenario("path1", overrides=defaults).drive == base.drive


def test_every_listed_default_is_accepted_as_an_override() -> None:
    keys = scenario_keys()
    assert keys["arm.waypoints.home.xyz_m"].default == load_scenario("path1").arm.home.pos
    defaults = {k: i.default for k, i in keys.items() if i.default is not None}
    s = load_scenario("path1", overrides=defaults)
    assert s.rover.max_steer_rad == pytest.approx(math.radians(60.0))
    assert s.arm.home_seed_rad == pytest.approx(load_scenario("path1").arm.home_seed_rad)
