"""A real server: uvicorn on 127.0.0.1 (in a thread, and ``rovertwin serve`` in a process)."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import threading
import time
from collections.abc import Iterator
from pathlib import Path

import httpx
import pytest

from server.config.settings import Settings
from server.serve import bind, server_for
from tests.api.helpers import served_in_thread, strict_json, wait_for

REPO = Path(__file__).resolve().parents[2]


@pytest.fixture
def live_server(settings: Settings) -> Iterator[str]:
    """uvicorn serving the app on a free port, in a thread; stopped with ``should_exit``."""
    with served_in_thread(settings, start_timeout_s=20.0) as url:
        yield url


def test_health_and_a_mission_over_http(live_server: str) -> None:
    with httpx.Client(base_url=live_server, timeout=10.0) as http:
        health = http.get("/api/health")
        assert health.status_code == 200 and strict_json(health)["status"] in ("ok", "degraded")
        started = http.post("/api/mission/start")
        assert started.status_code == 200, started.text
        assert strict_json(started)["state"]["mode"] == "driving"
        wait_for(lambda: strict_json(http.get("/api/state"))["speeds"]["v"] > 0.1)
        refused = http.post("/api/mission/start")
        assert refused.status_code == 409
        assert strict_json(refused) == {
            "code": "mission_active",
            "message": "a mission is already on (mode driving)",
            "field": None,
        }
        bad = http.put(
            "/api/speed",
            content=b'{"speed_mps": NaN}',
            headers={"content-type": "application/json"},
        )
        assert bad.status_code == 422 and strict_json(bad)["field"] == "speed_mps"


def free_port() -> int:
    sock = bind("127.0.0.1", 0)
    port: int = sock.getsockname()[1]
    sock.close()
    return port


@pytest.mark.parametrize("signum", [signal.SIGTERM, signal.SIGINT])
def test_serve_stops_cleanly_on_a_signal(tiny_scenario: Path, signum: int, tmp_path: Path) -> None:
    port = free_port()
    env = {**os.environ, "PYTHONUNBUFFERED": "1", "ROVERTWIN_DB": str(tmp_path / "runs.db")}
    command = [sys.executable, "-m", "server.cli", "serve", str(tiny_scenario)]
    command += ["--port", str(port), "--time-scale", "5"]
    proc = subprocess.Popen(
        command,
        cwd=REPO,
        env=env,
        stdout=subprocess.PIPE,
        stderr=subprocess.STDOUT,
        text=True,
    )
    try:
        url = f"http://127.0.0.1:{port}"

        def healthy() -> bool:
            try:
                return httpx.get(f"{url}/api/health", timeout=1.0).status_code == 200
            except httpx.TransportError:
                assert proc.poll() is None, "the server exited"
                return False

        wait_for(healthy, timeout_s=30.0, interval_s=0.1)
        proc.send_signal(signum)
        out, _ = proc.communicate(timeout=15.0)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
    assert proc.returncode == 0, out
    assert f"{url}/docs" in out and f"{url}/api/state" in out
    assert "Application shutdown complete" in out and "rovertwin: server stopped" in out
    assert "Traceback" not in out


def test_busy_port_is_one_line(capsys: pytest.CaptureFixture[str]) -> None:
    from server.cli import main

    sock = bind("127.0.0.1", 0)
    try:
        port = sock.getsockname()[1]
        start = time.monotonic()
        assert main(["serve", "--port", str(port)]) == 2
        assert time.monotonic() - start < 10.0
    finally:
        sock.close()
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1
    assert err.startswith(f"rovertwin: error: port: cannot listen on 127.0.0.1:{port}")


def test_telemetry_websocket_over_http(settings: Settings) -> None:
    """Frames over a real WebSocket; a server shutdown closes the socket promptly."""
    from websockets.exceptions import ConnectionClosed
    from websockets.sync.client import connect

    sock = bind("127.0.0.1", 0)
    port = sock.getsockname()[1]
    server = server_for(settings)
    server.config.log_level = "warning"
    thread = threading.Thread(target=server.run, kwargs={"sockets": [sock]}, daemon=True)
    thread.start()
    try:
        wait_for(lambda: server.started or not thread.is_alive(), timeout_s=20.0)
        with connect(f"ws://127.0.0.1:{port}/api/telemetry/ws?fields=t,v", open_timeout=10) as ws:
            frames = [json.loads(ws.recv(timeout=5)) for _ in range(3)]
            assert all(set(f) == {"seq", "t", "v", "mission_time_s"} for f in frames)
            assert frames[2]["seq"] > frames[0]["seq"]
            start = time.monotonic()
            server.should_exit = True
            with pytest.raises(ConnectionClosed):
                while True:
                    ws.recv(timeout=5)
        thread.join(15.0)
        assert not thread.is_alive()
        assert time.monotonic() - start < 5.0
    finally:
        server.should_exit = True
        thread.join(15.0)
        sock.close()
