"""Settings: defaults, ROVERTWIN_* variables, flags over variables, every range checked."""

from __future__ import annotations

import pytest

from server.cli import main
from server.settings import MIB, Settings, SettingsError, load_settings


def test_defaults() -> None:
    s = load_settings({})
    assert s == Settings()
    assert (s.host, s.port, s.scenario, s.time_scale) == ("127.0.0.1", 8000, "path1", 1.0)
    assert (s.telemetry_ws_hz, s.db_path, s.max_body_bytes) == (10.0, "rovertwin.db", MIB)


def test_environment_then_flags() -> None:
    env = {
        "ROVERTWIN_HOST": "0.0.0.0",
        "ROVERTWIN_PORT": "9001",
        "ROVERTWIN_SCENARIO": "path2",
        "ROVERTWIN_TIME_SCALE": "2.5",
        "ROVERTWIN_TELEMETRY_WS_HZ": "20",
        "ROVERTWIN_DB": "/data/twin.db",
        "ROVERTWIN_MAX_BODY_BYTES": "2048",
        "ROVERTWIN_SOMETHING_ELSE": "ignored",
    }
    s = load_settings(env)
    assert (s.host, s.port, s.scenario, s.time_scale) == ("0.0.0.0", 9001, "path2", 2.5)
    assert (s.telemetry_ws_hz, s.db_path, s.max_body_bytes) == (20.0, "/data/twin.db", 2048)
    s = load_settings(env, {"port": "9002", "time_scale": 4.0, "host": None})
    assert (s.port, s.time_scale, s.host) == (9002, 4.0, "0.0.0.0")


@pytest.mark.parametrize(
    ("env", "name"),
    [
        ({"ROVERTWIN_PORT": "0"}, "port"),
        ({"ROVERTWIN_PORT": "65536"}, "port"),
        ({"ROVERTWIN_PORT": "80.5"}, "port"),
        ({"ROVERTWIN_PORT": "http"}, "port"),
        ({"ROVERTWIN_TIME_SCALE": "0"}, "time_scale"),
        ({"ROVERTWIN_TIME_SCALE": "100.5"}, "time_scale"),
        ({"ROVERTWIN_TIME_SCALE": "nan"}, "time_scale"),
        ({"ROVERTWIN_TIME_SCALE": "inf"}, "time_scale"),
        ({"ROVERTWIN_TELEMETRY_WS_HZ": "0"}, "telemetry_ws_hz"),
        ({"ROVERTWIN_TELEMETRY_WS_HZ": "51"}, "telemetry_ws_hz"),
        ({"ROVERTWIN_MAX_BODY_BYTES": "10"}, "max_body_bytes"),
        ({"ROVERTWIN_MAX_BODY_BYTES": "1e6"}, "max_body_bytes"),
        ({"ROVERTWIN_HOST": ""}, "host"),
        ({"ROVERTWIN_HOST": "local host"}, "host"),
        ({"ROVERTWIN_SCENARIO": " "}, "scenario"),
        ({"ROVERTWIN_DB": ""}, "db_path"),
        ({"ROVERTWIN_DB": "a\x00b"}, "db_path"),
    ],
)
def test_bad_environment_names_the_setting(env: dict[str, str], name: str) -> None:
    with pytest.raises(SettingsError) as caught:
        load_settings(env)
    assert caught.value.name == name
    assert str(caught.value).startswith(f"{name}: ")
    assert next(iter(env)) in str(caught.value)


@pytest.mark.parametrize(
    ("flags", "name"),
    [
        ({"port": 70000}, "port"),
        ({"port": True}, "port"),
        ({"time_scale": -1.0}, "time_scale"),
        ({"time_scale": "fast"}, "time_scale"),
    ],
)
def test_bad_flags_name_the_flag(flags: dict[str, object], name: str) -> None:
    with pytest.raises(SettingsError) as caught:
        load_settings({}, flags)
    assert caught.value.name == name
    assert "--" + name.replace("_", "-") in str(caught.value)


def test_settings_check_themselves() -> None:
    with pytest.raises(SettingsError, match="time_scale"):
        Settings(time_scale=0.0)
    with pytest.raises(ValueError, match="unknown setting"):
        load_settings({}, {"colour": "red"})


@pytest.mark.parametrize(
    ("argv", "expected"),
    [
        (["serve", "--port", "70000"], "port: 70000 is outside [1, 65535] (from --port)"),
        (["serve", "--time-scale", "0"], "time_scale: 0 is outside (0, 100]"),
        (["serve", "--time-scale", "x"], "time_scale: expected a number"),
        (["serve", "no_such_scenario"], "scenario not found: no_such_scenario"),
        (["serve", "--port"], "expected one argument"),
    ],
)
def test_serve_with_bad_settings_is_one_line(
    argv: list[str], expected: str, capsys: pytest.CaptureFixture[str]
) -> None:
    assert main(argv) == 2
    captured = capsys.readouterr()
    err = captured.err.strip()
    assert len(err.splitlines()) == 1, err
    assert err.startswith("rovertwin: error:") and expected in err, err
    assert "Traceback" not in err and captured.out == ""


def test_serve_with_a_bad_environment(
    monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    monkeypatch.setenv("ROVERTWIN_TELEMETRY_WS_HZ", "100")
    assert main(["serve"]) == 2
    err = capsys.readouterr().err.strip()
    expected = "telemetry_ws_hz: 100 is outside (0, 50] (from ROVERTWIN_TELEMETRY_WS_HZ)"
    assert err == f"rovertwin: error: {expected}"


@pytest.mark.parametrize(
    ("text", "on"), [("1", True), ("on", True), ("TRUE", True), ("0", False), (" off ", False)]
)
def test_the_viewer_switch(text: str, on: bool) -> None:
    assert load_settings({}).viewer is True
    assert load_settings({"ROVERTWIN_VIEWER": text}).viewer is on


@pytest.mark.parametrize("text", ["", "2", "maybe", "nan"])
def test_a_bad_viewer_switch_names_the_setting(text: str) -> None:
    with pytest.raises(SettingsError) as err:
        load_settings({"ROVERTWIN_VIEWER": text})
    assert err.value.name == "viewer" and "ROVERTWIN_VIEWER" in err.value.message
    with pytest.raises(SettingsError):
        Settings(viewer=1)  # type: ignore[arg-type]
