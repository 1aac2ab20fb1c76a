"""The suite end to end, on one script with --quick (structure only, never speed)."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

from bench.figures import FIGURES

REPO = Path(__file__).resolve().parents[2]

pytestmark = pytest.mark.slow


def test_the_suite_runs_a_script_and_prints_one_table(tmp_path: Path) -> None:
    out = tmp_path / "suite.json"
    command = [sys.executable, "-m", "bench.suite", "--quick", "--only", "pickup"]
    done = subprocess.run(
        [*command, "--json", str(out)],
        cwd=REPO,
        capture_output=True,
        text=True,
        timeout=600,
        check=False,
    )
    assert done.returncode == 0, done.stdout[-3000:] + done.stderr[-3000:]
    doc = json.loads(out.read_text())
    assert set(doc) == {"when", "command", "machine", "rows", "scripts"}
    assert doc["command"].startswith("python -m bench.suite --quick --only pickup")
    assert {"cpu_model", "cores", "memory_gib", "python", "mujoco", "load_1min"} <= set(
        doc["machine"]
    )
    assert [r["label"] for r in doc["rows"]] == [f.label for f in FIGURES]
    pickup = doc["scripts"]["pickup"]
    assert pickup["status"] == "ok"
    assert pickup["figures"]["path1_runs_count"] == 2 and pickup["figures"]["path2_runs_count"] == 2
    assert 0 <= pickup["figures"]["stored_percent"] <= 100
    assert pickup["figures"]["ik_median_ms"] > 0
    rows = {r["label"]: r for r in doc["rows"]}
    assert rows["pickup success rate"]["number"] == pickup["figures"]["stored_percent"]
    assert rows["headless real-time factor, path 1 drive"]["value"] == "not run"
    streaming_there = (REPO / "bench" / "streaming.py").is_file()
    expected = "not run" if streaming_there else "not available (bench/streaming.py missing)"
    assert rows["streaming: server CPU per browser client"]["value"] == expected
    table = done.stdout[done.stdout.index("figure ") :].splitlines()
    assert table[0].split() == ["figure", "value", "unit", "target", "met"]
    assert len(table) >= len(FIGURES) + 2
