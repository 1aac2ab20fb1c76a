"""Campaign specs: the draws are reproducible; a bad spec is refused naming its field."""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import pytest

from server.campaign import SpecError, parse_spec, plan_runs
from server.campaign.results import same_campaign
from server.cli import main
from server.config.scenario_loader import SCENARIO_DIR
from tests.campaign.conftest import sweep, write_spec


def test_a_grid_multiplies_the_runs_and_draws_stay_in_their_ranges(short_scenario: Path) -> None:
    spec = parse_spec(sweep(short_scenario, runs=3))
    plans = plan_runs(spec)
    assert spec.total_runs == len(plans) == 6
    assert [p.values["drive.speed_mps"] for p in plans] == [0.6] * 3 + [1.0] * 3
    assert all(63.5 <= p.values["sample.x_m"] <= 64.2 for p in plans)
    assert len({p.seed for p in plans}) == 6
    assert len({p.values["sample.x_m"] for p in plans}) == 6


def test_the_same_seed_gives_the_same_runs_and_another_seed_others(short_scenario: Path) -> None:
    a = plan_runs(parse_spec(sweep(short_scenario)))
    b = plan_runs(parse_spec(sweep(short_scenario)))
    c = plan_runs(parse_spec(sweep(short_scenario, seed=12)))
    assert a == b
    assert [p.values for p in a] != [p.values for p in c]


def test_a_normal_draw_is_clipped_to_the_keys_range(short_scenario: Path) -> None:
    vary = {"arm.camera_noise_m": {"normal": [0.0, 0.04]}}  # range [0, 0.05]
    plans = plan_runs(parse_spec(sweep(short_scenario, runs=40, vary=vary)))
    values = [p.values["arm.camera_noise_m"] for p in plans]
    assert min(values) == 0.0 and max(values) <= 0.05
    assert any(0 < v < 0.05 for v in values)


def test_words_vary_by_choice(short_scenario: Path) -> None:
    vary = {"mission.kind": {"choice": ["drive", "drive_and_pick"]}}
    plans = plan_runs(parse_spec(sweep(short_scenario, runs=20, vary=vary)))
    assert {p.values["mission.kind"] for p in plans} == {"drive", "drive_and_pick"}


def test_a_disc_places_two_keys_uniformly_within_its_radius(short_scenario: Path) -> None:
    vary = {"sample.x_m,sample.y_m": {"disc": [63.9, 35.9, 0.5]}}
    spec = parse_spec(sweep(short_scenario, runs=400, vary=vary))
    assert spec.varied_keys[-2:] == ["sample.x_m", "sample.y_m"]
    plans = plan_runs(spec)
    r = [math.hypot(p.values["sample.x_m"] - 63.9, p.values["sample.y_m"] - 35.9) for p in plans]
    assert max(r) <= 0.5
    inner = sum(1 for x in r if x <= 0.5 / math.sqrt(2))  # half the disc's area
    assert 150 < inner < 250
    assert parse_spec(spec.to_json()) == spec  # the JSON form reads back the same


def test_a_spec_keeps_a_shipped_scenario_by_name_and_a_file_by_its_path(
    short_scenario: Path,
) -> None:
    shipped = parse_spec(sweep(short_scenario, scenario="path1", vary={}))
    assert shipped.to_json()["scenario"] == "path1"
    assert shipped.scenario_file == (SCENARIO_DIR / "path1.toml").resolve()
    assert parse_spec(shipped.to_json()) == shipped
    own = parse_spec(sweep(short_scenario, vary={}))
    assert own.to_json()["scenario"] == str(short_scenario.resolve())


def test_a_folder_that_named_the_same_scenario_by_its_path_is_the_same_campaign(
    short_scenario: Path,
) -> None:
    """``--resume`` of a folder whose spec.json holds the shipped scenario's resolved path
    (as specs were once stored) is this campaign; another scenario or seed is not."""
    spec = parse_spec(sweep(short_scenario, scenario="path1", vary={})).to_json()
    by_path = {**spec, "scenario": str((SCENARIO_DIR / "path1.toml").resolve())}
    assert same_campaign(by_path, spec) and same_campaign(spec, by_path)
    assert not same_campaign({**spec, "scenario": "path2"}, spec)
    assert not same_campaign({**by_path, "seed": spec["seed"] + 1}, spec)
    assert not same_campaign({**spec, "scenario": "nope"}, spec)


BAD: list[tuple[dict[str, Any], str]] = [
    ({"vary": {"drive.top_speed": {"uniform": [0.1, 0.2]}}}, "vary.drive.top_speed"),
    ({"vary": {"drive.speed_mps": {"uniform": [0.1, 5.0]}}}, "vary.drive.speed_mps.uniform"),
    ({"vary": {"drive.speed_mps": {"grid": [0.3, 1.5]}}}, "vary.drive.speed_mps.grid"),
    ({"vary": {"arm.camera_noise_m": {"choice": []}}}, "vary.arm.camera_noise_m.choice"),
    ({"vary": {"sample.x_m": {"uniform": [64.0, 63.0]}}}, "vary.sample.x_m.uniform"),
    ({"vary": {"sample.x_m": {"uniform": [math.nan, 63.0]}}}, "vary.sample.x_m.uniform"),
    ({"vary": {"sample.x_m": {"normal": [63.0, -1.0]}}}, "vary.sample.x_m.normal"),
    ({"vary": {"sample.x_m": {"beta": [1, 2]}}}, "vary.sample.x_m.beta"),
    ({"vary": {"mission.kind": {"choice": ["fly"]}}}, "vary.mission.kind.choice"),
    ({"vary": {"test.fault": {"choice": ["raise"]}}}, "vary.test.fault"),
    (
        {"vary": {"sample.x_m,sample.y_m": {"disc": [63.9, 35.9, -1]}}},
        "vary.sample.x_m,sample.y_m.disc",
    ),
    (
        {"vary": {"sample.x_m,sample.y_m": {"disc": [1e6, 35.9, 1]}}},
        "vary.sample.x_m,sample.y_m.disc",
    ),
    (
        {"vary": {"sample.x_m,sample.y_m": {"uniform": [1, 2]}}},
        "vary.sample.x_m,sample.y_m.uniform",
    ),
    ({"vary": {"sample.x_m": {"disc": [1, 2, 3]}}}, "vary.sample.x_m.disc"),
    (
        {"vary": {"sample.x_m,mission.kind": {"disc": [1, 2, 3]}}},
        "vary.sample.x_m,mission.kind.disc",
    ),
    ({"runs": 0}, "runs"),
    ({"runs": 2.5}, "runs"),
    ({"run_timeout_s": math.inf}, "run_timeout_s"),
    ({"mission": "swim"}, "mission"),
    ({"scenario": "no-such-scenario"}, "scenario"),
    ({"speed": 1}, "speed"),
]


@pytest.mark.parametrize(("change", "field"), BAD)
def test_a_bad_spec_is_refused_naming_its_field(
    short_scenario: Path, change: dict[str, Any], field: str
) -> None:
    with pytest.raises(SpecError) as err:
        parse_spec(sweep(short_scenario, **change))
    assert err.value.field == field
    assert field.split(".")[-1] in err.value.message


def test_the_cli_refuses_a_bad_spec_in_one_line_before_any_run(
    short_scenario: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    spec = write_spec(tmp_path, sweep(short_scenario, runs=0))
    out = tmp_path / "out"
    assert main(["campaign", str(spec), "--out", str(out), "--quiet"]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "Traceback" not in err
    assert err.startswith("rovertwin: error:") and "runs" in err
    assert not out.exists()


def test_the_cli_refuses_a_spec_that_is_not_toml(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    spec = tmp_path / "bad.toml"
    spec.write_text("name = \n", encoding="utf-8")
    assert main(["campaign", str(spec), "--quiet"]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "not valid TOML" in err


@pytest.mark.parametrize(
    ("content", "message"),
    [(None, "cannot read: No such file or directory"), ("name = \n", "not valid TOML/JSON: ")],
)
def test_the_cli_names_a_spec_file_once(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], content: str | None, message: str
) -> None:
    spec = tmp_path / "c1.toml"
    if content is not None:
        spec.write_text(content, encoding="utf-8")
    assert main(["campaign", str(spec), "--quiet"]) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith(f"rovertwin: error: {spec}: {message}"), err
    assert err.count("c1.toml") == 1, err


@pytest.mark.parametrize("key", ["name", "scenario", "runs", "seed"])
def test_a_missing_required_field_names_every_required_one(short_scenario: Path, key: str) -> None:
    doc = sweep(short_scenario)
    del doc[key]
    with pytest.raises(SpecError) as err:
        parse_spec(doc)
    assert err.value.field == key
    assert err.value.message == f"{key}: missing (a spec needs name, scenario, runs, seed)"
