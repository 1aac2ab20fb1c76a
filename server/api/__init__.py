"""The twin's REST and WebSocket API (FastAPI): ``create_app(settings)``.

Modules: ``app`` (the factory and lifespan), ``host`` (the running twin, its loop and the
thread-safe ways to read it), ``ring`` (recent telemetry frames), ``errors`` (the one error
shape), ``models`` (request and response bodies), ``views`` (snapshots → bodies), and one
router per concept: ``state``, ``mission``, ``path``, ``scenarios``, ``telemetry``.
"""

from __future__ import annotations

from server.api.app import create_app

__all__ = ["create_app"]
