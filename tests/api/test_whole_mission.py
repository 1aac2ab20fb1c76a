"""A whole served mission: drive the short path, stop, pick the sample and store it."""

from __future__ import annotations

import dataclasses
from typing import Any

from starlette.testclient import TestClient

from server.api import create_app
from server.settings import Settings
from tests.api.helpers import error_body, strict_json, wait_for


def finished(client: TestClient) -> dict[str, Any] | None:
    s: dict[str, Any] = strict_json(client.get("/api/state"))
    return s if s["mode"] in ("done", "failed") else None


def test_drive_stop_pick_and_store(settings: Settings) -> None:
    fast = dataclasses.replace(settings, time_scale=100.0)  # as fast as the machine allows
    with TestClient(create_app(fast)) as client:
        assert client.post("/api/mission/start").status_code == 200
        wait_for(lambda: strict_json(client.get("/api/state"))["mode"] == "arm", timeout_s=30.0)
        end = wait_for(lambda: finished(client), timeout_s=30.0, interval_s=0.05)
        assert end["mode"] == "done", end["failure_reason"]
        assert end["grasp"] == "stored" and end["arm_mode"] == "done"
        metrics = strict_json(client.get("/api/mission/metrics"))
        assert metrics["mission_success"] is True
        assert metrics["reached_goal"] is True and metrics["sample_stored"] is True
        assert metrics["final_mode"] == "done"
        err = error_body(client.post("/api/arm/pickup"), 409)
        assert err["code"] == "arm_busy"
        phases = {
            r["phase"] for r in strict_json(client.get("/api/telemetry?fields=phase"))["rows"]
        }
        assert "arm" in phases or "done" in phases
