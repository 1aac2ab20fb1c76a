"""Campaigns on real Dask clusters: the same results as a serial run, faults isolated, resume.

Every mission is a drive-only run of the 4 m path. The serial reference runs in this process
(``workers=0``); the cluster runs use a ``LocalCluster`` of 2 worker processes and an external
scheduler with 2 workers (``dask scheduler`` / ``dask worker`` subprocesses on loopback).
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import pytest

from server.campaign import parse_spec, run_campaign
from server.cli import main
from tests.campaign.conftest import EXTERNAL_WORKERS, mission_columns, sweep, write_spec


@pytest.fixture(scope="module")
def serial(short_scenario: Path, tmp_path_factory: pytest.TempPathFactory) -> list[dict[str, Any]]:
    out = tmp_path_factory.mktemp("serial") / "out"
    outcome = run_campaign(
        parse_spec(sweep(short_scenario)), out, workers=0, progress=False, figures=False
    )
    assert outcome.executed == 4
    return outcome.records


def test_the_serial_reference_drives_every_run_to_the_goal(serial: list[dict[str, Any]]) -> None:
    assert [r["status"] for r in serial] == ["succeeded"] * 4
    speeds = sorted({r["speed_set_mps"] for r in serial})
    assert speeds == [0.6, 1.0]  # the grid reached the twin
    looks = {r["drive.lookahead_m"] for r in serial}
    assert len(looks) == 4


def test_a_local_cluster_of_two_processes_matches_the_serial_run(
    short_scenario: Path, serial: list[dict[str, Any]], tmp_path: Path
) -> None:
    out = tmp_path / "local"
    outcome = run_campaign(parse_spec(sweep(short_scenario)), out, workers=2, progress=False)
    assert outcome.summary["workers"] == 2
    assert mission_columns(outcome.records) == mission_columns(serial)
    summary = json.loads((out / "summary.json").read_text())
    assert summary["runs"] == 4 and summary["succeeded"] == 4
    assert summary["success_rate_ci95"][0] < 1.0 == summary["success_rate_ci95"][1]
    assert (out / "figures" / "success_vs_drive_speed_mps.png").stat().st_size > 1000


def test_an_external_cluster_matches_the_serial_run_and_names_its_workers(
    short_scenario: Path,
    serial: list[dict[str, Any]],
    external_cluster: str,
    tmp_path: Path,
    capsys: pytest.CaptureFixture[str],
) -> None:
    spec = write_spec(tmp_path, sweep(short_scenario))
    out = tmp_path / "external"
    code = main(
        ["campaign", str(spec), "--out", str(out), "--scheduler", external_cluster, "--quiet"]
    )
    assert code == 0, capsys.readouterr().err
    rows = [json.loads(line) for line in (out / "runs.jsonl").read_text().splitlines()]
    assert mission_columns(rows) == mission_columns(serial)
    assert {r["worker"] for r in rows} <= set(EXTERNAL_WORKERS)
    import pyarrow.parquet as pq

    table = pq.read_table(out / "runs.parquet").to_pylist()
    assert mission_columns(table) == mission_columns(serial)
    csv_lines = (out / "runs.csv").read_text().splitlines()
    assert len(csv_lines) == 5 and csv_lines[0].startswith("index,seed,drive.speed_mps")
    assert "4/4 succeeded" in capsys.readouterr().out


def test_faults_are_isolated_and_resume_runs_only_what_is_missing(
    short_scenario: Path, external_cluster: str, tmp_path: Path
) -> None:
    faults = ["none", "raise", "hang", "crash", "none"]
    spec_doc = sweep(
        short_scenario,
        name="faults",
        runs=1,
        # A run takes well under a second on an idle machine, "hang" sleeps 0.5 s a step:
        # 40 s leaves a normal run room on a machine whose workers get a sliver of the CPU.
        run_timeout_s=40.0,
        vary={"test.fault": {"grid": faults}, "drive.speed_mps": {"choice": [1.0]}},
    )
    spec_doc_env = _with_seams(spec_doc)
    out = tmp_path / "faults"
    outcome = run_campaign(spec_doc_env, out, scheduler=external_cluster, progress=False)
    status = {r["test.fault"]: r["status"] for r in outcome.records}
    assert len(outcome.records) == 5
    assert status == {"none": "succeeded", "raise": "error", "hang": "timeout", "crash": "crashed"}
    reasons = {r["test.fault"]: r["failure_reason"] for r in outcome.records}
    assert "raises" in reasons["raise"] and "40 s" in reasons["hang"]
    assert "worker" in reasons["crash"]
    assert outcome.summary["failures"] and outcome.summary["succeeded"] == 2

    # An interrupted campaign: two finished runs are lost from the folder; resume reruns them.
    lines = (out / "runs.jsonl").read_text().splitlines()
    keep = [ln for ln in lines if json.loads(ln)["test.fault"] != "none"]
    (out / "runs.jsonl").write_text("\n".join(keep) + "\n")
    again = run_campaign(spec_doc_env, out, scheduler=external_cluster, resume=True, progress=False)
    assert again.executed == 2
    assert sorted(r["index"] for r in again.records) == [0, 1, 2, 3, 4]
    new = [r for r in again.records if r["test.fault"] == "none"]
    assert [r["status"] for r in new] == ["succeeded", "succeeded"]


def test_a_folder_with_another_campaign_is_refused(
    short_scenario: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "out"
    out.mkdir()
    (out / "spec.json").write_text("{}")
    spec = write_spec(tmp_path, sweep(short_scenario))
    assert main(["campaign", str(spec), "--out", str(out), "--workers", "0", "--quiet"]) == 2
    assert "--resume" in capsys.readouterr().err
    assert main(["campaign", str(spec), "--out", str(out), "--resume", "--quiet"]) == 2
    assert "another campaign" in capsys.readouterr().err


def _with_seams(doc: dict[str, Any]) -> Any:
    """Parse a spec that uses the test seam (allowed while parsing, in this process only)."""
    import os

    from server.campaign.overrides import TEST_SEAMS_ENV

    os.environ[TEST_SEAMS_ENV] = "1"
    try:
        return parse_spec(doc)
    finally:
        del os.environ[TEST_SEAMS_ENV]


def test_an_unreachable_scheduler_is_one_line_and_leaves_no_folder(
    short_scenario: Path,
    tmp_path: Path,
    capsys: pytest.CaptureFixture[str],
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    from server.campaign import runner

    monkeypatch.setattr(runner, "CONNECT_TIMEOUT_S", 1.0)
    spec = write_spec(tmp_path, sweep(short_scenario))
    out = tmp_path / "out"
    argv = ["campaign", str(spec), "--out", str(out), "--scheduler", "tcp://127.0.0.1:9"]
    assert main([*argv, "--quiet"]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "cannot reach the scheduler" in err
    assert not out.exists()


@pytest.mark.parametrize("address", ["foo", "tcp://host", "http://127.0.0.1:8786", "tcp://h:0"])
@pytest.mark.parametrize("given", ["flag", "environment"])
def test_a_malformed_scheduler_address_is_one_line_and_leaves_no_folder(
    short_scenario: Path,
    tmp_path: Path,
    capsys: pytest.CaptureFixture[str],
    monkeypatch: pytest.MonkeyPatch,
    address: str,
    given: str,
) -> None:
    spec = write_spec(tmp_path, sweep(short_scenario))
    out = tmp_path / "out"
    argv = ["campaign", str(spec), "--out", str(out), "--quiet"]
    if given == "flag":
        argv += ["--scheduler", address]
    else:
        monkeypatch.setenv("ROVERTWIN_DASK_SCHEDULER", address)
    assert main(argv) == 2
    err = capsys.readouterr().err.strip()
    source = "--scheduler" if given == "flag" else "ROVERTWIN_DASK_SCHEDULER"
    assert len(err.splitlines()) == 1 and err.startswith(f"rovertwin: error: {source}: "), err
    assert not out.exists()


def test_a_local_cluster_starts_no_more_workers_than_runs(
    short_scenario: Path, tmp_path: Path
) -> None:
    doc = sweep(short_scenario)
    outcome = run_campaign(parse_spec(doc), tmp_path / "out", workers=64, progress=False)
    assert outcome.summary["workers"] == 4  # one per run of the 2 × 2 grid
    assert [r["status"] for r in outcome.records] == ["succeeded"] * 4


def test_more_local_workers_than_the_server_allows_are_refused(
    short_scenario: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    spec = write_spec(tmp_path, sweep(short_scenario))
    argv = ["campaign", str(spec), "--out", str(tmp_path / "out"), "--workers", "257"]
    assert main([*argv, "--quiet"]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "0..256" in err, err
