"""Mission commands over the API: start → driving → pause → resume → stop, and refusals."""

from __future__ import annotations

from typing import Any

import pytest
from starlette.testclient import TestClient

from tests.api.helpers import error_body, strict_json, wait_for


def state(client: TestClient) -> dict[str, Any]:
    body: dict[str, Any] = strict_json(client.get("/api/state"))
    return body


def command(client: TestClient, url: str) -> dict[str, Any]:
    response = client.post(url)
    assert response.status_code == 200, response.text
    body: dict[str, Any] = strict_json(response)
    assert set(body) == {"command_id", "status", "state"}
    assert body["status"] == "accepted" and isinstance(body["command_id"], int)
    return body


def refused(client: TestClient, url: str, code: str) -> None:
    err = error_body(client.post(url), 409)
    assert (err["code"], err["field"]) == (code, None)


def moving(client: TestClient) -> dict[str, Any] | None:
    s = state(client)
    return s if s["speeds"]["v"] > 0.1 else None


def stopped(client: TestClient) -> dict[str, Any] | None:
    s = state(client)
    return s if abs(s["speeds"]["v"]) < 0.02 else None


def test_start_pause_resume_stop(client: TestClient) -> None:
    refused(client, "/api/mission/pause", "not_driving")
    refused(client, "/api/mission/resume", "not_paused")
    refused(client, "/api/mission/stop", "not_active")
    started = command(client, "/api/mission/start")
    assert started["state"]["mode"] == "driving" and started["state"]["phase"] == "driving"
    refused(client, "/api/mission/start", "mission_active")
    wait_for(lambda: moving(client))
    paused = command(client, "/api/mission/pause")
    assert paused["state"]["mode"] == "paused"
    assert paused["command_id"] > started["command_id"]
    refused(client, "/api/mission/pause", "not_driving")
    x_paused = wait_for(lambda: stopped(client))["pose"]["x"]
    resumed = command(client, "/api/mission/resume")
    assert resumed["state"]["mode"] == "driving"
    assert wait_for(lambda: moving(client))["pose"]["x"] > x_paused
    stop = command(client, "/api/mission/stop")
    assert stop["state"]["mode"] == "idle"
    wait_for(lambda: stopped(client))
    assert state(client)["mode"] == "idle"


def test_pickup_refused_while_moving(client: TestClient) -> None:
    command(client, "/api/mission/start")
    refused(client, "/api/arm/pickup", "rover_moving")  # driving, before it even rolls
    wait_for(lambda: moving(client))
    refused(client, "/api/arm/pickup", "rover_moving")
    assert state(client)["mode"] == "driving"
    assert state(client)["arm_mode"] == "off"


def test_reset_returns_to_the_start(client: TestClient) -> None:
    x0 = state(client)["pose"]["x"]
    command(client, "/api/mission/start")
    wait_for(lambda: (s := moving(client)) and s["pose"]["x"] > x0 + 0.2)
    reset = command(client, "/api/mission/reset")["state"]
    assert reset["mode"] == "idle"
    assert reset["sim_time_s"] < 0.5
    assert reset["pose"]["x"] == pytest.approx(x0, abs=0.1)


def test_speed_and_path_commands_answer_the_new_state(client: TestClient) -> None:
    before = state(client)
    response = client.put("/api/speed", json={"speed_mps": 0.2})
    assert response.status_code == 200, response.text
    assert strict_json(response)["speeds"]["speed_set"] == 0.2
    waypoints = [[57.93, 36.49], [59.0, 36.3], [61.0, 36.0]]
    response = client.put("/api/path", json={"waypoints": waypoints})
    assert response.status_code == 200, response.text
    body = strict_json(response)
    assert body["path_version"] == before["path_version"] + 1
    path = strict_json(client.get("/api/path"))
    assert path["waypoints"] == waypoints and path["path_version"] == body["path_version"]
    assert path["length_m"] > 3.0
    response = client.put("/api/speed", json={"speed_mps": 0})  # an integer is a number
    assert strict_json(response)["speeds"]["speed_set"] == 0.0


def test_the_rover_follows_a_new_path(client: TestClient) -> None:
    waypoints = [[57.93, 36.49], [59.5, 36.49]]
    assert client.put("/api/path", json={"waypoints": waypoints}).status_code == 200
    command(client, "/api/mission/start")
    wait_for(lambda: state(client)["pose"]["x"] > 58.5, timeout_s=20.0)


def test_metrics_of_the_served_mission(client: TestClient) -> None:
    err = error_body(client.get("/api/mission/metrics"), 409)
    assert err["code"] == "no_mission"
    command(client, "/api/mission/start")
    wait_for(lambda: moving(client))
    metrics = strict_json(client.get("/api/mission/metrics"))
    assert metrics["final_mode"] == "driving"
    assert metrics["scenario"] == "tiny"
    assert metrics["control_steps"] > 10
    assert metrics["mission_success"] is False
    assert metrics["cross_track_max_m"] < 0.5
    assert metrics["wall_time_s"] > 0


def test_commands_when_the_loop_is_down(client: TestClient) -> None:
    session = client.app.state.host.session  # type: ignore[attr-defined]
    session.stop()
    health = client.get("/api/health")
    assert health.status_code == 503
    assert strict_json(health)["status"] == "unavailable"
    err = error_body(client.post("/api/mission/start"), 503)
    assert err["code"] == "sim_unavailable"
    err = error_body(client.put("/api/speed", json={"speed_mps": 0.2}), 503)
    assert err["code"] == "sim_unavailable"
    assert error_body(client.get("/api/telemetry.csv"), 503)["code"] == "sim_unavailable"


def test_a_stopped_missions_telemetry_ends_at_the_stop(client: TestClient) -> None:
    command(client, "/api/mission/start")
    wait_for(lambda: moving(client))
    stop_t = command(client, "/api/mission/stop")["state"]["sim_time_s"]
    t_later = wait_for(lambda: (t := state(client)["sim_time_s"]) > stop_t + 0.5 and t)
    lines = client.get("/api/telemetry.csv").text.splitlines()
    header = lines[0].split(",")
    last = dict(zip(header, lines[-1].split(","), strict=True))
    assert float(last["t"]) <= stop_t + 1e-6 < t_later
    assert last["phase"] == "idle"
    assert strict_json(client.get("/api/mission/metrics"))["final_mode"] == "idle"
