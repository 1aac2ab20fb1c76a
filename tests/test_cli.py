"""The command line: whole runs with reports, and one-line errors with exit code 2."""

from __future__ import annotations

import json
import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import scipy.io

from server.cli import main
from server.twin.telemetry import CSV_COLUMNS

SHORT_PATH = "x,y\n57.93,36.49\n60.0,36.40\n62.0,36.10\n"
SHORT_SAMPLE = "63.95,35.90"  # 2 m past the short path's end, within the arm's reach
REQUIRED_COLUMNS = [
    "t",
    "x",
    "y",
    "z",
    "roll",
    "pitch",
    "yaw",
    "v",
    "v_cmd",
    "steer_LF",
    "steer_RF",
    "steer_LB",
    "steer_RB",
    "steer_LF_cmd",
    "omega_LF",
    "omega_RB",
    "omega_LF_cmd",
    "rocker_L",
    "rocker_R",
    "bogie_L",
    "bogie_R",
    "tau_drive_LF",
    "phase",
]


def one_line_error(capsys: pytest.CaptureFixture[str]) -> str:
    err = capsys.readouterr().err.strip()
    assert "Traceback" not in err
    assert len(err.splitlines()) == 1, err
    assert err.startswith("rovertwin: error:")
    return err


@pytest.fixture(scope="module")
def short_report(tmp_path_factory: pytest.TempPathFactory) -> Path:
    folder = tmp_path_factory.mktemp("cli")
    path = folder / "short.csv"
    path.write_text(SHORT_PATH, encoding="utf-8")
    report = folder / "report"
    args = ["run", "path1", "--path", str(path), "--report", str(report), "--quiet"]
    assert main([*args, "--sample", SHORT_SAMPLE]) == 0
    return report


def test_report_files(short_report: Path) -> None:
    names = {p.name for p in short_report.iterdir()}
    expected = {"telemetry.csv", "metrics.json", "desired_path.csv", "path_xy.png"}
    expected |= {"steering.png", "wheel_speeds.png", "chassis_speed.png", "attitude.png"}
    expected |= {"suspension.png", "torques.png", "arm_ee_path.png", "arm_joints.png"}
    expected |= {"arm_torques.png", "mission.mp4"}
    assert expected <= names


def test_telemetry_csv_columns(short_report: Path) -> None:
    lines = (short_report / "telemetry.csv").read_text(encoding="utf-8").splitlines()
    header = lines[0].split(",")
    assert header == list(CSV_COLUMNS)
    assert set(REQUIRED_COLUMNS) <= set(header)
    first = dict(zip(header, lines[1].split(","), strict=True))
    assert first["phase"] == "driving"
    assert float(first["t"]) == 0.0
    assert len(lines) > 100


def test_metrics_json(short_report: Path) -> None:
    m = json.loads((short_report / "metrics.json").read_text(encoding="utf-8"))
    for key in (
        "cross_track_rms_m",
        "cross_track_max_m",
        "final_position_error_m",
        "reached_goal",
        "sim_time_s",
        "wall_time_s",
        "real_time_factor",
        "wheel_contact_fraction",
    ):
        assert key in m
    assert m["reached_goal"] is True
    assert m["sample_stored"] is True
    assert m["mission_success"] is True
    assert len(m["ee_waypoint_errors_m"]) == 6
    assert set(m["wheel_contact_fraction"]) == {"LF", "LM", "LB", "RF", "RM", "RB"}
    assert m["real_time_factor"] > 0


def test_path_override_starts_at_its_first_waypoint(short_report: Path) -> None:
    lines = (short_report / "telemetry.csv").read_text(encoding="utf-8").splitlines()
    header = lines[0].split(",")
    row = dict(zip(header, lines[1].split(","), strict=True))
    assert math.hypot(float(row["x"]) - 57.93, float(row["y"]) - 36.49) < 0.05
    heading = math.atan2(36.40 - 36.49, 60.0 - 57.93)
    assert abs(float(row["yaw"]) - heading) < 0.03


def test_mat_file_with_struct_name(tmp_path: Path) -> None:
    x = np.array([[57.93], [59.5], [61.0]])
    y = np.array([[36.49], [36.45], [36.2]])
    f = tmp_path / "target_path.mat"
    scipy.io.savemat(
        f,
        {
            "rover_path1": {"x": x, "y": y, "z": x * 0, "name": "rover_path1"},
            "rover_path2": {"x": x + 0.5, "y": y, "z": x * 0, "name": "rover_path2"},
        },
    )
    report = tmp_path / "r"
    args = ["run", "path1", "--path", f"{f}:rover_path2", "--report", str(report)]
    assert main([*args, "--quiet", "--no-plots", "--no-video", "--sample", "63.5,36.2"]) == 0
    desired = np.loadtxt(report / "desired_path.csv", delimiter=",", skiprows=1)
    np.testing.assert_allclose(desired[:, 0], x[:, 0] + 0.5)


@pytest.mark.parametrize(
    ("content", "suffix"),
    [
        (None, ".csv"),  # missing file
        ("x,y\n1,2\n", ".csv"),  # one point
        ("x,y\n57,36\nnan,36\n", ".csv"),  # non-finite
        ("[[57, 36], [58, Infinity]]", ".json"),  # non-finite token
        ("not,numbers\nat,all\n", ".csv"),  # malformed
        ("x,y\n0,0\n5,0\n", ".csv"),  # off the terrain
        ("garbage bytes", ".mat"),
        ("0,0", ".xyz"),  # unsupported type
    ],
)
def test_bad_path_files(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], content: str | None, suffix: str
) -> None:
    f = tmp_path / f"p{suffix}"
    if content is not None:
        f.write_text(content, encoding="utf-8")
    report = tmp_path / "r"
    assert main(["run", "path1", "--path", str(f), "--report", str(report)]) == 2
    one_line_error(capsys)
    assert not report.exists(), "bad input must change nothing"


@pytest.mark.parametrize("sample", ["nan,1", "1", "a,b", "0,0"])
def test_bad_sample(capsys: pytest.CaptureFixture[str], sample: str) -> None:
    assert main(["run", "path1", "--sample", sample]) == 2
    assert "sample" in one_line_error(capsys)


@pytest.mark.parametrize("speed", ["nan", "inf", "-0.1", "fast", "5", "0", "-0", "0.04"])
def test_bad_speed(capsys: pytest.CaptureFixture[str], speed: str) -> None:
    assert main(["run", "path1", "--speed", speed]) == 2
    assert "speed" in one_line_error(capsys)


def test_unknown_scenario(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["run", "marsbase"]) == 2
    assert "path1" in one_line_error(capsys)


def test_console_script_errors_without_traceback(tmp_path: Path) -> None:
    exe = Path(sys.executable).with_name("rovertwin")
    done = subprocess.run(
        [str(exe), "run", "path1", "--path", str(tmp_path / "none.csv")],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert done.returncode == 2
    assert "Traceback" not in done.stderr
    assert done.stderr.count("\n") == 1


def test_model_writes_the_compiled_mjcf(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    import mujoco

    out = tmp_path / "rover.xml"
    assert main(["model", "path1", "--out", str(out)]) == 0
    assert "model written" in capsys.readouterr().out
    m = mujoco.MjModel.from_xml_path(str(out))
    # Terrain, rover, arm, sample, the 16 drives and the sensors, as simulated.
    assert m.nhfield == 1 and m.nactuator == 16
    assert m.body("sample").id > 0 and m.body("arm_link6").id > 0
    assert m.opt.cone == mujoco.mjtCone.mjCONE_ELLIPTIC
    assert m.sensor("imu_arm_base_quat").id >= 0
    welds = m.eq_type == mujoco.mjtEq.mjEQ_WELD
    assert welds.sum() == 2 and not m.eq_active0[welds].any()  # no weld is active at load
    # Every drive's force depends on its joint's state (no bare torque motor).
    assert np.all(m.actuator_biastype == mujoco.mjtBias.mjBIAS_AFFINE)


@pytest.mark.parametrize(
    "argv",
    [
        ["model", "nope", "--out", "x.xml"],
        ["model", "path1", "--out", "model.txt"],
        ["model", "path1", "--out", "/no/such/folder/x.xml"],
        ["model", "path1"],
    ],
)
def test_model_bad_input_is_one_line_and_exit_2(
    argv: list[str], capsys: pytest.CaptureFixture[str]
) -> None:
    assert main(argv) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith("rovertwin") and "\n" not in err


def test_out_names_the_report_folder_as_in_campaign(tmp_path: Path) -> None:
    """``--out DIR`` is ``--report DIR`` (the campaign command's name for its folder)."""
    path = tmp_path / "short.csv"
    path.write_text(SHORT_PATH, encoding="utf-8")
    out = tmp_path / "by-out"
    args = ["run", "path1", "--path", str(path), "--drive-only", "--no-plots", "--no-video"]
    assert main([*args, "--out", str(out), "--quiet"]) == 0
    metrics = json.loads((out / "metrics.json").read_text(encoding="utf-8"))
    assert metrics["reached_goal"] is True
    assert (out / "telemetry.csv").is_file()
