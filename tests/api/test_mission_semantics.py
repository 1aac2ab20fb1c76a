"""Mission commands whose answers are the truth about their effect (served twin, real loop):
Start far from the path is refused, a reset publishes the placed rover with zero commands,
the deadline counts driving time only and is published, Start in done and an unreachable
pickup are refused without changing anything, a latched fault and a set speed of 0 show why
the rover stands."""

from __future__ import annotations

import math
import re
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import pytest
from starlette.testclient import TestClient

from server.config.settings import Settings
from server.serve import create_app
from tests.api.helpers import error_body, strict_json, wait_for

FAR_PATH = [[66.0, 32.0], [68.58, 30.28], [70.28, 30.30]]
"""The end of the seed's path 1: its start lies ~9 m from the tiny scenario's start."""
CURVE_AWAY = [[57.93, 39.49], [62.0, 39.10]]
"""Parallel to the tiny path, 3 m to its north: set while driving, the rover steers hard."""


def state(client: TestClient) -> dict[str, Any]:
    body: dict[str, Any] = strict_json(client.get("/api/state"))
    return body


def accepted(client: TestClient, method: str, url: str, body: Any = None) -> dict[str, Any]:
    response = client.request(method, url, json=body)
    assert response.status_code == 200, response.text
    answer: dict[str, Any] = strict_json(response)
    return answer


def moving(client: TestClient) -> dict[str, Any] | None:
    s = state(client)
    return s if s["speeds"]["v"] > 0.1 else None


def settled(client: TestClient) -> dict[str, Any] | None:
    s = state(client)
    return s if s["sim_time_s"] > 1.3 else None


def runs(client: TestClient) -> list[dict[str, Any]]:
    listed: list[dict[str, Any]] = strict_json(client.get("/api/runs"))["runs"]
    return listed


@pytest.fixture
def db_client(settings: Settings, tmp_path: Path) -> Iterator[TestClient]:
    """A fresh twin with its own (empty) run store."""
    fresh = settings.replace(db_path=str(tmp_path / "runs.db"), time_scale=50.0)
    with TestClient(create_app(fresh)) as c:
        yield c


def test_start_far_from_the_path_is_refused_until_a_reset_places_the_rover(
    client: TestClient,
) -> None:
    accepted(client, "PUT", "/api/path", {"waypoints": FAR_PATH})
    before = state(client)
    err = error_body(client.post("/api/mission/start"), 409)
    assert err["code"] == "far_from_path", err
    found = re.fullmatch(
        r"the rover is (\d+\.\d) m from the path's start; reset to place it there",
        err["message"],
    )
    assert found is not None, err["message"]
    pose = before["pose"]
    distance = math.hypot(pose["x"] - FAR_PATH[0][0], pose["y"] - FAR_PATH[0][1])
    assert float(found.group(1)) == pytest.approx(distance, abs=0.1)
    # The refusal changed nothing: idle, where it stood, no deadline.
    after = state(client)
    assert after["mode"] == "idle" and after["deadline_s"] is None
    assert math.hypot(after["pose"]["x"] - pose["x"], after["pose"]["y"] - pose["y"]) < 0.05
    # A reset places the rover at the new path's start; then Start drives it.
    placed = accepted(client, "POST", "/api/mission/reset")["state"]
    assert placed["pose"]["x"] == pytest.approx(FAR_PATH[0][0], abs=0.1)
    assert placed["pose"]["y"] == pytest.approx(FAR_PATH[0][1], abs=0.1)
    assert accepted(client, "POST", "/api/mission/start")["state"]["mode"] == "driving"


def test_a_reset_publishes_the_placed_rover_with_zero_commands(client: TestClient) -> None:
    accepted(client, "POST", "/api/mission/start")
    wait_for(lambda: moving(client), timeout_s=20.0)
    accepted(client, "PUT", "/api/path", {"waypoints": CURVE_AWAY})  # steer hard to the north

    def steering_hard() -> dict[str, Any] | None:
        s = state(client)
        return s if max(abs(v) for v in s["steering"]["cmd"].values()) > 0.1 else None

    wait_for(steering_hard, timeout_s=20.0)
    reset = accepted(client, "POST", "/api/mission/reset")["state"]
    assert reset["mode"] == "idle" and reset["speeds"]["v_cmd"] == 0.0
    assert all(v == 0.0 for v in reset["steering"]["cmd"].values()), reset["steering"]
    assert all(v == 0.0 for v in reset["wheel_speeds"]["cmd"].values())
    assert reset["pose"]["y"] == pytest.approx(CURVE_AWAY[0][1], abs=0.1)
    wait_for(lambda: state(client)["seq"] > reset["seq"] + 10)
    fields = "t,cross_track,alpha,curvature_cmd,v_cmd,steer_LF_cmd,steer_RB_cmd,omega_LF_cmd"
    page = strict_json(client.get("/api/telemetry", params={"fields": fields, "limit": 2000}))
    fresh = [r for r in page["rows"] if r["seq"] >= reset["seq"]]
    assert len(fresh) > 10
    for row in fresh:  # no stale cross-track or full-lock steering from before the reset
        assert all(row[f] == 0.0 for f in fields.split(",")[1:]), row


def test_the_deadline_counts_driving_time_only_and_is_fixed_at_start(client: TestClient) -> None:
    idle = state(client)
    assert idle["deadline_s"] is None and idle["driving_time_s"] == 0.0
    length = strict_json(client.get("/api/path"))["length_m"]
    speed = idle["speeds"]["speed_set"]
    started = accepted(client, "POST", "/api/mission/start")["state"]
    deadline = started["deadline_s"]
    assert deadline == pytest.approx(60.0 + 3.0 * length / speed, rel=1e-9)
    wait_for(lambda: moving(client), timeout_s=20.0)
    paused = accepted(client, "POST", "/api/mission/pause")["state"]
    used = paused["driving_time_s"]
    assert 0.0 < used < paused["sim_time_s"]
    later = wait_for(lambda: (s := state(client))["sim_time_s"] > paused["sim_time_s"] + 2 and s)
    assert later["driving_time_s"] == used  # a paused mission does not use its time
    # The speed slider does not move the deadline once the mission started.
    assert accepted(client, "PUT", "/api/speed", {"speed_mps": 0.1})["deadline_s"] == deadline
    accepted(client, "POST", "/api/mission/resume")
    driving = wait_for(lambda: (s := state(client))["driving_time_s"] > used + 0.5 and s)
    assert driving["deadline_s"] == deadline and driving["mode"] == "driving"


def test_speed_zero_while_driving_shows_the_rover_holding(client: TestClient) -> None:
    accepted(client, "POST", "/api/mission/start")
    wait_for(lambda: moving(client), timeout_s=20.0)
    assert state(client)["safety"]["hold_reason"] is None
    holding = accepted(client, "PUT", "/api/speed", {"speed_mps": 0.0})
    assert holding["mode"] == "driving" and holding["safety"]["hold_reason"] == "speed_zero"
    assert holding["safety"]["held"] is False  # the profile stops it, not the gate
    stood = wait_for(lambda: (s := state(client))["speeds"]["v"] < 0.02 and s, timeout_s=20.0)
    assert stood["safety"]["hold_reason"] == "speed_zero"
    used = stood["driving_time_s"]
    later = wait_for(lambda: (s := state(client))["sim_time_s"] > stood["sim_time_s"] + 2 and s)
    assert later["driving_time_s"] == used  # holding does not use the mission's time
    going = accepted(client, "PUT", "/api/speed", {"speed_mps": 0.3})
    assert going["safety"]["hold_reason"] is None


def test_pickup_out_of_reach_is_refused_and_changes_nothing(db_client: TestClient) -> None:
    client = db_client
    before = wait_for(lambda: settled(client))  # the sample is ~6 m away, beyond the arm
    err = error_body(client.post("/api/arm/pickup"), 409)
    assert err["code"] == "sample_out_of_reach", err
    assert "out of reach" in err["message"]
    after = state(client)
    assert after["mode"] == "idle" and after["arm_mode"] == "off"
    assert after["failure_reason"] is None and after["grasp"] == "free"
    assert after["arm_joints"]["q_cmd"] == before["arm_joints"]["q_cmd"]
    assert runs(client) == []


def test_start_in_done_is_refused_and_stores_no_empty_run(db_client: TestClient) -> None:
    client = db_client
    accepted(client, "POST", "/api/mission/start")
    wait_for(lambda: state(client)["mode"] in ("done", "failed"), timeout_s=120.0)
    assert state(client)["mode"] == "done"
    stored = wait_for(lambda: (r := runs(client)) and r[0]["status"] == "done" and r)
    err = error_body(client.post("/api/mission/start"), 409)
    assert err["code"] == "mission_done" and "reset" in err["message"], err
    assert state(client)["mode"] == "done"
    t = state(client)["sim_time_s"]
    wait_for(lambda: state(client)["sim_time_s"] > t + 3.0)  # a run would have begun by now
    assert runs(client) == stored  # no empty run
    accepted(client, "POST", "/api/mission/reset")
    assert accepted(client, "POST", "/api/mission/start")["state"]["mode"] == "driving"


def test_a_latched_fault_names_the_hold_and_resume_is_refused(settings: Settings) -> None:
    faulty = settings.replace(fault_injection=True)
    with TestClient(create_app(faulty)) as client:
        accepted(client, "POST", "/api/mission/start")
        wait_for(lambda: moving(client), timeout_s=20.0)
        accepted(client, "POST", "/api/test/inject", {"kind": "controller_exception"})
        held = wait_for(lambda: (s := state(client))["faults"] and s, timeout_s=10.0)
        assert held["mode"] == "paused" and held["safety"]["hold_reason"] == "fault"
        assert held["safety"]["held"] is True
        err = error_body(client.post("/api/mission/resume"), 409)
        assert err["code"] == "fault_active"
        cleared = accepted(client, "POST", "/api/faults/clear")["state"]
        assert cleared["mode"] == "paused" and cleared["safety"]["hold_reason"] is None
        assert accepted(client, "POST", "/api/mission/resume")["state"]["mode"] == "driving"


def test_a_run_whose_path_changed_is_stored_with_the_path_it_ended_on(
    db_client: TestClient,
) -> None:
    client = db_client
    accepted(client, "POST", "/api/mission/start")
    wait_for(lambda: moving(client), timeout_s=20.0)
    accepted(client, "PUT", "/api/path", {"waypoints": CURVE_AWAY})  # a new path mid-drive
    wait_for(lambda: state(client)["mode"] in ("done", "failed"), timeout_s=120.0)
    run = wait_for(lambda: (r := runs(client)) and r[0]["status"] != "running" and r[0])
    assert run["label"] == "scenario tiny, then sent path (2 points)", run
    assert run["path_origin"] == "sent"
    replay = strict_json(client.get(f"/api/runs/{run['id']}/replay", params={"qpos": "false"}))
    assert replay["path"] == CURVE_AWAY  # the path the metrics measure against
    metrics = strict_json(client.get(f"/api/runs/{run['id']}/metrics"))
    length = math.hypot(CURVE_AWAY[1][0] - CURVE_AWAY[0][0], CURVE_AWAY[1][1] - CURVE_AWAY[0][1])
    assert metrics["path_length_m"] == pytest.approx(length, rel=1e-9)
