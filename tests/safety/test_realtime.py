"""Real time under bad actors: while a mission drives at time scale 1 in a real
``rovertwin serve`` process, a client hammers the API (writes without the token, over the
rate limit, oversize, malformed, and refused teleop); the mission goes on unharmed at a
real-time factor of at least 0.95."""

from __future__ import annotations

import time
from collections import Counter
from pathlib import Path

import httpx

from tests.api.helpers import strict_json, wait_for
from tests.safety.conftest import TOKEN, client
from tests.safety.test_durability import serving

ATTACK_S = 6.0
"""How long the attack lasts [s, wall clock]."""
MIN_RTF = 0.95
"""The issue's floor on the real-time factor."""


def test_the_mission_keeps_real_time_under_bad_actors(tiny_scenario: Path, tmp_path: Path) -> None:
    big = b'{"waypoints": [' + b"[60.0, 36.0]," * 100_000 + b"[61.0, 36.0]]}"
    token = {"ROVERTWIN_TOKEN": TOKEN}  # the default write rate (20/s, bursts of 40)
    with (
        serving(tiny_scenario, tmp_path / "runs.db", 1.0, token) as (_, url),
        client(url) as http,
        httpx.Client(base_url=url) as anon,
    ):
        assert http.post("/api/mission/start").status_code == 200
        wait_for(lambda: strict_json(http.get("/api/state"))["speeds"]["v"] > 0.1, 10.0)
        first = strict_json(anon.get("/api/health"))
        wall0 = time.monotonic()
        codes: Counter[int] = Counter()
        while time.monotonic() - wall0 < ATTACK_S:
            codes[anon.post("/api/mission/stop").status_code] += 1
            codes[anon.put("/api/speed", json={"speed_mps": 0.0}).status_code] += 1
            json_headers = {"content-type": "application/json"}
            codes[http.put("/api/path", content=big, headers=json_headers).status_code] += 1
            codes[
                http.put(
                    "/api/speed", content=b'{"speed_mps": NaN}', headers=json_headers
                ).status_code
            ] += 1
            codes[http.put("/api/teleop", json={"speed_mps": 0.2}).status_code] += 1
            codes[anon.get("/api/state").status_code] += 1
        last = strict_json(anon.get("/api/health"))
        wall1 = time.monotonic()
        state = strict_json(http.get("/api/state"))
    rtf = (last["sim_time_s"] - first["sim_time_s"]) / (wall1 - wall0)
    print(f"real-time factor {rtf:.3f} over {wall1 - wall0:.1f} s; answers {dict(codes)}")
    assert rtf >= MIN_RTF, (rtf, codes)
    assert last["real_time_factor"] >= MIN_RTF and last["status"] == "ok"
    assert {401, 413, 429, 200} <= set(codes), codes
    assert codes[409] + codes[422] > 0 and 500 not in codes and 503 not in codes, codes
    # Nothing the attack sent changed the mission.
    assert state["mode"] in ("driving", "arm") and state["faults"] == []
    assert state["speeds"]["speed_set"] > 0.0
