"""The server's settings: defaults, ``ROVERTWIN_*`` environment variables, then flags.

Every value is checked against its range; a bad one raises ``SettingsError`` naming the
setting and where it came from (``port: 70000 is outside [1, 65535] (from --port)``).
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Final

ENV_PREFIX: Final = "ROVERTWIN_"

MIB: Final = 2**20

ENV_NAMES: Final[Mapping[str, str]] = {
    "host": "ROVERTWIN_HOST",
    "port": "ROVERTWIN_PORT",
    "scenario": "ROVERTWIN_SCENARIO",
    "time_scale": "ROVERTWIN_TIME_SCALE",
    "telemetry_ws_hz": "ROVERTWIN_TELEMETRY_WS_HZ",
    "db_path": "ROVERTWIN_DB",
    "max_body_bytes": "ROVERTWIN_MAX_BODY_BYTES",
    "viewer": "ROVERTWIN_VIEWER",
}
"""The environment variable of each setting."""

RANGES: Final[Mapping[str, tuple[float, float]]] = {
    "port": (1, 65535),
    "time_scale": (0.0, 100.0),
    "telemetry_ws_hz": (0.0, 50.0),
    "max_body_bytes": (1024, 16 * MIB),
}
"""Numeric ranges; ``time_scale`` and ``telemetry_ws_hz`` exclude their lower bound."""

_OPEN_BELOW: Final = frozenset({"time_scale", "telemetry_ws_hz"})
_SWITCHES: Final = frozenset({"viewer"})
"""On/off settings: ``1``/``0``, ``true``/``false``, ``on``/``off``, ``yes``/``no``."""
_SWITCH_TEXT: Final[Mapping[str, bool]] = {
    "1": True,
    "true": True,
    "on": True,
    "yes": True,
    "0": False,
    "false": False,
    "off": False,
    "no": False,
}
_MAX_TEXT: Final = 4096


class SettingsError(ValueError):
    """A setting that cannot be used; ``name`` is the setting's name (``port``)."""

    def __init__(self, message: str, name: str) -> None:
        super().__init__(message)
        self.message = message
        self.name = name


@dataclass(frozen=True)
class Settings:
    """How the server runs. Constructing one checks every value."""

    host: str = "127.0.0.1"
    """Interface to listen on."""
    port: int = 8000
    """TCP port, 1–65535."""
    scenario: str = "path1"
    """Scenario name (``scenarios/NAME.toml``) or a .toml file to load at start."""
    time_scale: float = 1.0
    """Simulated seconds per wall-clock second, in (0, 100]."""
    telemetry_ws_hz: float = 10.0
    """Frames per second on the telemetry WebSocket, in (0, 50]."""
    db_path: str = "rovertwin.db"
    """The database file (missions and their telemetry)."""
    max_body_bytes: int = MIB
    """Largest request body accepted [bytes]; larger ones get 413."""
    viewer: bool = True
    """Serve the live 3D view (viser, relayed at ``/viewer/``)."""

    def __post_init__(self) -> None:
        for f in dataclasses.fields(self):
            _check(f.name, getattr(self, f.name), "")


def _where(source: str) -> str:
    return f" (from {source})" if source else ""


def _check(name: str, value: object, source: str) -> None:
    """Raise SettingsError unless ``value`` is a valid value of setting ``name``."""
    where = _where(source)
    if name in _SWITCHES:
        if not isinstance(value, bool):
            raise SettingsError(f"{name}: expected on or off, got {value!r}{where}", name)
        return
    if name in ("host", "scenario", "db_path"):
        if not isinstance(value, str):
            raise SettingsError(f"{name}: expected text, got {type(value).__name__}{where}", name)
        if not value.strip():
            raise SettingsError(f"{name}: must not be empty{where}", name)
        if len(value) > _MAX_TEXT or not value.isprintable():
            raise SettingsError(f"{name}: not a usable value{where}", name)
        if name == "host" and any(c.isspace() for c in value):
            raise SettingsError(f"{name}: must not contain spaces{where}", name)
        return
    lo, hi = RANGES[name]
    integer = name in ("port", "max_body_bytes")
    if isinstance(value, bool) or not isinstance(value, int | float):
        raise SettingsError(f"{name}: expected a number, got {type(value).__name__}{where}", name)
    if integer and not isinstance(value, int):
        raise SettingsError(f"{name}: expected an integer, got {value!r}{where}", name)
    if not math.isfinite(value):
        raise SettingsError(f"{name}: must be finite, got {value}{where}", name)
    low_ok = value > lo if name in _OPEN_BELOW else value >= lo
    if not (low_ok and value <= hi):
        bracket = "(" if name in _OPEN_BELOW else "["
        raise SettingsError(f"{name}: {value:g} is outside {bracket}{lo:g}, {hi:g}]{where}", name)


def _parse(name: str, text: str, source: str) -> object:
    """A setting's value from text (an environment variable or a flag)."""
    if name in _SWITCHES:
        switch = _SWITCH_TEXT.get(text.strip().lower())
        if switch is None:
            raise SettingsError(
                f"{name}: expected 1 or 0 (on/off), got {text!r}{_where(source)}", name
            )
        return switch
    if name in ("host", "scenario", "db_path"):
        return text
    kind = int if name in ("port", "max_body_bytes") else float
    try:
        return kind(text.strip())
    except ValueError:
        noun = "an integer" if kind is int else "a number"
        raise SettingsError(
            f"{name}: expected {noun}, got {text!r}{_where(source)}", name
        ) from None


def load_settings(
    environ: Mapping[str, str] | None = None,
    flags: Mapping[str, object] | None = None,
) -> Settings:
    """Settings from defaults, then ``ROVERTWIN_*`` variables in ``environ``, then ``flags``.

    ``flags`` maps setting names to values (None: not given); text values are parsed like
    environment variables. Unknown ``ROVERTWIN_*`` variables are ignored (other tools share
    the prefix); an unknown flag name is a programming error (ValueError).
    """
    environ = environ or {}
    values: dict[str, object] = {}
    for name, env in ENV_NAMES.items():
        if env in environ:
            values[name] = _parse(name, environ[env], env)
            _check(name, values[name], env)
    for name, value in (flags or {}).items():
        if name not in ENV_NAMES:
            raise ValueError(f"unknown setting: {name}")
        if value is None:
            continue
        source = "--" + name.replace("_", "-")
        values[name] = _parse(name, value, source) if isinstance(value, str) else value
        _check(name, values[name], source)
    return Settings(**values)  # type: ignore[arg-type]
