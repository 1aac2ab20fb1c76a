"""The container's health probe against a stand-in server on 127.0.0.1."""

from __future__ import annotations

import http.server
import socket
import threading
from collections.abc import Iterator
from dataclasses import dataclass, field

import pytest

from server.healthcheck import default_url, main


@dataclass
class Answer:
    """What the stand-in answers, and the headers it was sent."""

    status: int = 200
    body: bytes = b'{"status": "ok"}'
    seen: list[dict[str, str]] = field(default_factory=list)


@pytest.fixture
def stand_in() -> Iterator[tuple[str, Answer]]:
    answer = Answer()

    class Handler(http.server.BaseHTTPRequestHandler):
        def do_GET(self) -> None:
            answer.seen.append({k.lower(): v for k, v in self.headers.items()})
            self.send_response(answer.status)
            self.send_header("content-type", "application/json")
            self.send_header("content-length", str(len(answer.body)))
            self.end_headers()
            self.wfile.write(answer.body)

        def log_message(self, format: str, *args: object) -> None:
            pass

    server = http.server.ThreadingHTTPServer(("127.0.0.1", 0), Handler)
    thread = threading.Thread(target=server.serve_forever, daemon=True)
    thread.start()
    try:
        yield f"http://127.0.0.1:{server.server_address[1]}/api/health", answer
    finally:
        server.shutdown()
        server.server_close()
        thread.join(5.0)


def test_healthy_when_the_loop_is_stepping(stand_in: tuple[str, Answer]) -> None:
    url, _ = stand_in
    assert main(["--url", url], environ={}) == 0


@pytest.mark.parametrize(
    ("status", "body"),
    [
        (503, b'{"status": "unavailable"}'),
        (200, b'{"status": "unavailable"}'),
        (200, b"<html>not json</html>"),
        (200, b"[1, 2]"),
        (500, b"boom"),
    ],
)
def test_unhealthy_otherwise(stand_in: tuple[str, Answer], status: int, body: bytes) -> None:
    url, answer = stand_in
    answer.status, answer.body = status, body
    assert main(["--url", url], environ={}) == 1


def test_unhealthy_when_nothing_listens(capsys: pytest.CaptureFixture[str]) -> None:
    with socket.socket() as sock:
        sock.bind(("127.0.0.1", 0))
        port = sock.getsockname()[1]  # bound, not listening: connections are refused
        assert main(["--timeout", "2"], environ={"ROVERTWIN_PORT": str(port)}) == 1
    assert f"no answer from http://127.0.0.1:{port}/api/health" in capsys.readouterr().err


def test_the_default_url_follows_the_port_setting() -> None:
    assert default_url({}) == "http://127.0.0.1:8000/api/health"
    assert default_url({"ROVERTWIN_PORT": "9123"}) == "http://127.0.0.1:9123/api/health"


def test_the_token_is_sent_as_a_bearer_token(stand_in: tuple[str, Answer]) -> None:
    url, answer = stand_in
    assert main(["--url", url], environ={"ROVERTWIN_TOKEN": "s3cret"}) == 0
    assert main(["--url", url], environ={}) == 0
    assert answer.seen[0].get("authorization") == "Bearer s3cret"
    assert "authorization" not in answer.seen[1]
