"""Helpers of the API tests: strict JSON, polling with a deadline, the error-body shape."""

from __future__ import annotations

import json
import time
from collections.abc import Callable, Mapping
from typing import Any, Protocol, TypeVar

T = TypeVar("T")

ERROR_KEYS = {"code", "message", "field"}


class Response(Protocol):
    """What the tests read of an HTTP response (the test client's or a live server's)."""

    @property
    def status_code(self) -> int: ...

    @property
    def text(self) -> str: ...

    @property
    def headers(self) -> Mapping[str, str]: ...


def _no_constants(name: str) -> Any:
    raise AssertionError(f"the response holds {name}: JSON has no NaN or Infinity")


def strict_json(response: Response) -> Any:
    """The body as JSON, failing on NaN/Infinity tokens."""
    return json.loads(response.text, parse_constant=_no_constants)


def wait_for(probe: Callable[[], T | None], timeout_s: float = 10.0, interval_s: float = 0.02) -> T:
    """Poll ``probe`` until it returns something truthy (AssertionError at the deadline)."""
    deadline = time.monotonic() + timeout_s
    while True:
        value = probe()
        if value:
            return value
        if time.monotonic() > deadline:
            raise AssertionError(f"condition not met within {timeout_s} s")
        time.sleep(interval_s)


def error_body(response: Response, status: int) -> dict[str, Any]:
    """Check an error answer: its status and the exact ``{"code", "message", "field"}`` shape."""
    assert response.status_code == status, response.text
    assert response.headers["content-type"].startswith("application/json")
    body: dict[str, Any] = strict_json(response)
    assert set(body) == ERROR_KEYS, body
    assert isinstance(body["code"], str) and body["code"]
    assert isinstance(body["message"], str) and body["message"]
    assert body["field"] is None or isinstance(body["field"], str)
    assert "Traceback" not in body["message"]
    return body
