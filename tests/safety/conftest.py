"""Fixtures of the safety tests: the tiny scenario, settings with fault injection and a
token, a real uvicorn server on a free port, and authorised HTTP clients."""

from __future__ import annotations

import contextlib
import dataclasses
import threading
from collections.abc import Iterator
from pathlib import Path

import httpx
import pytest

from server.api.serve import bind, server_for
from server.settings import Settings
from tests.api.conftest import write_scenario
from tests.api.helpers import wait_for

TOKEN = "safety-token-0123456789abcdef"
AUTH = {"Authorization": f"Bearer {TOKEN}"}


@pytest.fixture(scope="session")
def tiny_scenario(tmp_path_factory: pytest.TempPathFactory) -> Path:
    return write_scenario(tmp_path_factory.mktemp("scenario"))


@pytest.fixture
def fault_settings(tiny_scenario: Path, tmp_path: Path) -> Settings:
    """Fast-forwarded ×5, fault injection on, a token, no practical write limit."""
    return Settings(
        scenario=str(tiny_scenario),
        time_scale=5.0,
        db_path=str(tmp_path / "runs.db"),
        token=TOKEN,
        fault_injection=True,
        write_rate_per_s=10000.0,
        write_burst=100000,
    )


@contextlib.contextmanager
def live(settings: Settings) -> Iterator[str]:
    """uvicorn serving the app on a free loopback port, in a thread: its base URL."""
    sock = bind("127.0.0.1", 0)
    port = sock.getsockname()[1]
    server = server_for(dataclasses.replace(settings, port=port))
    server.config.log_level = "warning"
    thread = threading.Thread(target=server.run, kwargs={"sockets": [sock]}, daemon=True)
    thread.start()
    try:
        wait_for(lambda: server.started or not thread.is_alive(), timeout_s=30.0)
        assert server.started
        yield f"http://127.0.0.1:{port}"
    finally:
        server.should_exit = True
        thread.join(15.0)
        sock.close()
    assert not thread.is_alive()


@contextlib.contextmanager
def client(url: str) -> Iterator[httpx.Client]:
    """An HTTP client of ``url`` that carries the token."""
    with httpx.Client(base_url=url, timeout=10.0, headers=AUTH) as http:
        yield http
