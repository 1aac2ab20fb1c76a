"""``GET /api/health`` and ``GET /api/state``."""

from __future__ import annotations

from fastapi import APIRouter
from fastapi.responses import JSONResponse, Response
from starlette import status

from .deps import HostDep, SessionDep
from .errors import responses
from .host import SimUnavailableError
from .models import Health, State
from .views import finite, state_of

router = APIRouter(prefix="/api", tags=["state"])


@router.get(
    "/health",
    response_model=Health,
    responses={503: {"model": Health, "description": "The simulation loop is not running."}},
)
def health(host: HostDep) -> JSONResponse:
    """Liveness of the simulation loop: 503 when it stopped or has not stepped for 0.5 s."""
    try:
        session = host.session
    except SimUnavailableError as err:
        body = Health(
            status="unavailable",
            sim_time_s=None,
            real_time_factor=None,
            seconds_since_step=None,
            steps=0,
            overruns=0,
            reason=str(err),
        )
        return JSONResponse(body.model_dump(), status_code=status.HTTP_503_SERVICE_UNAVAILABLE)
    runner = session.runner
    problem = session.problem()
    body = Health(
        status="ok" if problem is None else "unavailable",
        sim_time_s=finite(session.twin.snapshot.t),
        real_time_factor=finite(runner.real_time_factor),
        seconds_since_step=finite(runner.seconds_since_step),
        steps=runner.steps,
        overruns=runner.overruns,
        reason=problem,
    )
    code = status.HTTP_200_OK if problem is None else status.HTTP_503_SERVICE_UNAVAILABLE
    return JSONResponse(body.model_dump(), status_code=code)


@router.get("/state", response_model=State, responses=responses(503))
def state(session: SessionDep) -> Response:
    """The latest published state: pose, speeds, steering, wheels, arm, sample, mission.

    Many clients poll this faster than the twin publishes (25 Hz): the body is serialised
    once per snapshot and the same bytes answer every request until the next one.
    """
    snap = session.twin.snapshot
    cached = session.state_body
    if cached is None or cached[0] != snap.seq:
        cached = (snap.seq, state_of(snap).model_dump_json().encode())
        session.state_body = cached  # a tuple swapped whole: safe across request threads
    return Response(cached[1], media_type="application/json")
