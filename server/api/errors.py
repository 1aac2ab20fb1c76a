"""Every error the API answers, as one JSON shape: ``{"code", "message", "field"}``.

``code`` is machine-readable (``invalid_path``, ``mission_active``…), ``message`` one sentence
for people, ``field`` the dotted name of the offending input (``speed_mps``,
``waypoints.3`` for the fourth waypoint, ``file``) or null. No handler echoes the request's
input back, and none lets a traceback out. What a message or field does quote of the input
(a field's name, a file's name) is bounded and escaped by ``ErrorBody`` itself: at most
``MAX_MESSAGE_CHARS`` / ``MAX_FIELD_CHARS`` characters, control, format (bidi) and
separator characters written as ``\\uXXXX``.
"""

from __future__ import annotations

import logging
import unicodedata
from collections.abc import Mapping, Sequence
from typing import Any, Final

from fastapi import FastAPI, Request, WebSocket
from fastapi.exceptions import RequestValidationError, WebSocketRequestValidationError
from fastapi.responses import JSONResponse, Response
from pydantic import BaseModel, ConfigDict, Field, field_validator
from starlette import status
from starlette.exceptions import HTTPException as StarletteHTTPException

from server.config.schema import explain
from server.path_files import PathError
from server.session.twin_session import SimUnavailableError
from server.store.records import RunStoreError
from server.twin.inputs import InputRefusedError

log = logging.getLogger("rovertwin.api")

_HTTP_CODES: Final[Mapping[int, str]] = {
    400: "bad_request",
    401: "unauthorized",
    404: "not_found",
    405: "method_not_allowed",
    408: "request_timeout",
    413: "body_too_large",
    415: "unsupported_media_type",
    429: "rate_limited",
}

_VALIDATION_CODES: Final[Mapping[str, str]] = {
    "json_invalid": "invalid_json",
    "extra_forbidden": "unknown_field",
    "missing": "missing_field",
    "finite_number": "not_finite",
}

_LOCATIONS: Final = ("body", "query", "path", "header", "cookie")

MAX_MESSAGE_CHARS: Final = 300
"""Longest error message answered [characters]; longer ones end in "…"."""
MAX_FIELD_CHARS: Final = 100
"""Longest ``field`` answered [characters]."""
_ESCAPED_CATEGORIES: Final = frozenset({"Cc", "Cf", "Cs", "Co", "Cn", "Zl", "Zp"})
"""Unicode categories written as escapes: controls, format characters (the bidi overrides
among them), surrogates, private-use and unassigned code points, line/paragraph separators."""


def bounded_text(text: str, limit: int) -> str:
    """``text`` with odd characters escaped (``\\u202e``) and cut to ``limit`` characters."""
    head = text[: limit + 1]  # never walk a huge input
    shown = "".join(
        (f"\\u{ord(c):04x}" if ord(c) <= 0xFFFF else f"\\U{ord(c):08x}")
        if unicodedata.category(c) in _ESCAPED_CATEGORIES
        else c
        for c in head
    )
    if len(shown) > limit or len(text) > limit:
        return shown[: limit - 1] + "…"
    return shown


class ErrorBody(BaseModel):
    """The body of every 4xx/5xx answer."""

    model_config = ConfigDict(extra="forbid")

    code: str = Field(description="Machine-readable reason, e.g. `invalid_path`, `not_driving`.")
    message: str = Field(description="One sentence for people.")
    field: str | None = Field(
        description="Dotted name of the offending input (`waypoints.3`, `speed_mps`) or null."
    )

    @field_validator("message")
    @classmethod
    def _bounded_message(cls, value: str) -> str:
        return bounded_text(value, MAX_MESSAGE_CHARS)

    @field_validator("field")
    @classmethod
    def _bounded_field(cls, value: str | None) -> str | None:
        return None if value is None else bounded_text(value, MAX_FIELD_CHARS)


class ApiError(Exception):
    """An error to answer as ``ErrorBody`` with ``status``."""

    def __init__(
        self,
        status_code: int,
        code: str,
        message: str,
        field: str | None = None,
        headers: Mapping[str, str] | None = None,
    ):
        super().__init__(message)
        self.status_code = status_code
        self.code = code
        self.message = message
        self.field = field
        self.headers = dict(headers or {})


def error_response(
    status_code: int, code: str, message: str, field: str | None = None
) -> JSONResponse:
    """The JSON response of an error."""
    body = ErrorBody(code=code, message=message, field=field)
    return JSONResponse(body.model_dump(), status_code=status_code)


def responses(*codes: int) -> dict[int | str, dict[str, Any]]:
    """OpenAPI ``responses=`` entries documenting ``ErrorBody`` for these status codes.

    400 belongs on every route with a body: a body that cannot be decoded at all (not UTF-8,
    broken multipart) is a bad request, not a validation error.
    """
    return {code: {"model": ErrorBody} for code in codes}


def waypoint_field(field: str | None, index: int | None) -> str | None:
    """``waypoints`` + index → ``waypoints.3``."""
    if index is None:
        return field
    return f"{field or 'waypoints'}.{index}"


def path_error(err: PathError, code: str = "invalid_path") -> ApiError:
    """A PathError (bad waypoints, unreadable file) as a 422."""
    return ApiError(
        status.HTTP_422_UNPROCESSABLE_CONTENT,
        code,
        err.message,
        waypoint_field(err.field, err.index),
    )


def _field_of(loc: Sequence[Any]) -> str | None:
    parts = list(loc)
    if parts and parts[0] in _LOCATIONS:
        parts = parts[1:]
    if len(parts) > 2 and parts[0] == "waypoints":
        parts = parts[:2]  # waypoints.3.1 → waypoints.3: the waypoint, as PathError names it
    return ".".join(str(p) for p in parts) or None


def validation_body(errors: Sequence[Any]) -> ErrorBody:
    """The first validation error, without its ``input`` (it may be huge, NaN or hostile)."""
    if not errors:
        return ErrorBody(code="invalid_input", message="the request is not valid", field=None)
    # A misspelt name shows as "unknown" and "missing" at once: the unknown one says more.
    unknown = [e for e in errors if e.get("type") == "extra_forbidden"]
    first: Mapping[str, Any] = (unknown or list(errors))[0]
    kind = str(first.get("type", ""))
    loc = tuple(first.get("loc", ()))
    code = _VALIDATION_CODES.get(kind, "invalid_input")
    if kind == "json_invalid":
        ctx = first.get("ctx") or {}
        detail = ctx.get("error") if isinstance(ctx, Mapping) else None
        reason = f" ({detail})" if isinstance(detail, str) and len(detail) < 100 else ""
        return ErrorBody(code=code, message=f"the body is not valid JSON{reason}", field=None)
    field = _field_of(loc)
    if field is None and loc[:1] == ("body",):
        message = (
            "the request body is missing" if kind == "missing" else "the body must be a JSON object"
        )
        code = "missing_body" if kind == "missing" else code
        return ErrorBody(code=code, message=message, field=None)
    text = "unknown field" if kind == "extra_forbidden" else _in_our_words(first, field)
    others = len(errors) - 1
    more = f" (and {others} more problem{'s' if others > 1 else ''})" if others else ""
    message = f"{field}: {text}{more}" if field else f"{text}{more}"
    return ErrorBody(code=code, message=message, field=field)


def _in_our_words(error: Mapping[str, Any], field: str | None) -> str:
    """A validation error as our sentence (the config's wording, ``explain``), never
    pydantic's own ("List should have at least 2 items after validation"); the input is
    not quoted."""
    kind = str(error.get("type", ""))
    ctx = error.get("ctx") or {}
    if field == "waypoints" and kind in ("too_short", "too_long"):
        got = ctx.get("actual_length")
        if kind == "too_short":
            return f"a path needs at least {ctx.get('min_length')} waypoints, got {got}"
        return f"a path may have at most {ctx.get('max_length')} waypoints, got {got}"
    if kind in ("literal_error", "enum"):
        return f"must be one of {ctx.get('expected', 'the documented values')}"
    if kind == "finite_number":
        return "must be a finite number (not NaN or infinity)"
    details: Any = error
    return explain(details, {}, secret=True)


async def _api_error(request: Request, exc: Exception) -> Response:
    assert isinstance(exc, ApiError)
    response = error_response(exc.status_code, exc.code, exc.message, exc.field)
    response.headers.update(exc.headers)
    return response


async def _sim_unavailable(request: Request, exc: Exception) -> Response:
    assert isinstance(exc, SimUnavailableError)
    response = error_response(status.HTTP_503_SERVICE_UNAVAILABLE, "sim_unavailable", str(exc))
    if exc.command_id is not None:  # a write: its log entry says whether it was applied
        response.headers["Command-Id"] = str(exc.command_id)
    return response


async def _run_store(request: Request, exc: Exception) -> Response:
    """A stored run that cannot be read (a damaged page, a full disk): 503 for that request,
    the server goes on."""
    log.error("run store error on %s %s: %s", request.method, request.url.path, exc)
    return error_response(
        status.HTTP_503_SERVICE_UNAVAILABLE,
        "run_store_error",
        "the run database cannot serve this request (it may be damaged)",
    )


async def _validation(request: Request, exc: Exception) -> Response:
    assert isinstance(exc, RequestValidationError)
    body = validation_body(exc.errors())
    return JSONResponse(body.model_dump(), status_code=status.HTTP_422_UNPROCESSABLE_CONTENT)


async def _http(request: Request, exc: Exception) -> Response:
    assert isinstance(exc, StarletteHTTPException)
    code = _HTTP_CODES.get(exc.status_code, "http_error")
    if isinstance(exc.detail, str) and len(exc.detail) <= 200:
        message = exc.detail
    else:
        message = "the request cannot be served"
    response = error_response(exc.status_code, code, message)
    if exc.headers:
        response.headers.update(exc.headers)
    return response


async def _internal(request: Request, exc: Exception) -> Response:
    log.error("internal error on %s %s", request.method, request.url.path, exc_info=exc)
    return error_response(500, "internal_error", "internal server error")


async def _ws_validation(websocket: WebSocket, exc: Exception) -> None:
    await websocket.close(code=status.WS_1008_POLICY_VIOLATION, reason="invalid request")


async def _input_refused(request: Request, exc: Exception) -> JSONResponse:
    """An input the twin's core refused (``server.twin.inputs``): 422, its code and field."""
    assert isinstance(exc, InputRefusedError)
    return error_response(status.HTTP_422_UNPROCESSABLE_CONTENT, exc.code, exc.message, exc.field)


def install_error_handlers(app: FastAPI) -> None:
    """Map every error to ``ErrorBody`` (validation, HTTP, ours, and unexpected ones)."""
    app.add_exception_handler(ApiError, _api_error)
    app.add_exception_handler(InputRefusedError, _input_refused)
    app.add_exception_handler(SimUnavailableError, _sim_unavailable)
    app.add_exception_handler(RunStoreError, _run_store)
    app.add_exception_handler(RequestValidationError, _validation)
    app.add_exception_handler(StarletteHTTPException, _http)
    app.add_exception_handler(WebSocketRequestValidationError, _ws_validation)
    app.add_exception_handler(Exception, _internal)
