"""The server's settings: defaults, ``ROVERTWIN_*`` environment variables, then flags.

``Settings`` is a frozen pydantic-settings model: each field carries its type, default, range
and unit, and its environment variable is ``ROVERTWIN_`` + the field's name in capitals
(``port`` → ``ROVERTWIN_PORT``) unless the field names another (``db_path`` →
``ROVERTWIN_DB``); ``env_name`` tells it. A bad value raises ``SettingsError`` naming the
setting and where it came from (``port: 70000 is outside [1, 65535] (from --port)``). The
access token is a secret: no message, repr or log shows its value.
"""

from __future__ import annotations

import ipaddress
from collections.abc import Mapping
from typing import Any, Final

from pydantic import Field, ValidationError, model_validator
from pydantic_settings import (
    BaseSettings,
    EnvSettingsSource,
    PydanticBaseSettingsSource,
    SettingsConfigDict,
)

from server.config.schema import KeyInfo, describe, dotted_key, explain
from server.config.setting_types import (
    Float,
    HostNames,
    HostText,
    Int,
    Networks,
    Origins,
    SchedulerAddress,
    Secret,
    Switch,
    Text,
)

ENV_PREFIX: Final = "ROVERTWIN_"

MIB: Final = 2**20

MAX_CAMPAIGN_WORKERS: Final = 256
"""Most local worker processes a campaign may start (the server's and the CLI's)."""


class SettingsError(ValueError):
    """A setting that cannot be used; ``name`` is the setting's name (``port``)."""

    def __init__(self, message: str, name: str) -> None:
        super().__init__(message)
        self.message = message
        self.name = name


class Settings(BaseSettings):
    """How the server runs. Constructing one checks every value (and ``host`` vs ``token``);
    it reads no environment (``load_settings`` does)."""

    model_config = SettingsConfigDict(
        env_prefix=ENV_PREFIX,
        case_sensitive=False,
        frozen=True,
        extra="forbid",
        allow_inf_nan=False,
        validate_default=True,
        validate_by_name=True,
        validate_by_alias=True,
        loc_by_alias=False,
    )

    host: HostText = Field(
        default="127.0.0.1",
        min_length=1,
        max_length=255,
        description="Interface to listen on; anything but a loopback address needs token",
    )
    port: Int = Field(default=8000, ge=1, le=65535, description="TCP port [1]")
    scenario: Text = Field(
        default="path1",
        min_length=1,
        max_length=4096,
        description="Scenario name (scenarios/NAME.toml) or a .toml file to load at start",
    )
    time_scale: Float = Field(
        default=1.0, gt=0.0, le=100.0, description="Simulated seconds per wall-clock second [1]"
    )
    telemetry_ws_hz: Float = Field(
        default=10.0,
        gt=0.0,
        le=50.0,
        description="Frames per second on the telemetry WebSocket [Hz]",
    )
    db_path: Text = Field(
        default="rovertwin.db",
        min_length=1,
        max_length=4096,
        validation_alias="ROVERTWIN_DB",
        description="The database file (missions and their telemetry)",
    )
    max_body_bytes: Int = Field(
        default=MIB,
        ge=1024,
        le=16 * MIB,
        description="Largest request body accepted; larger get 413 [B]",
    )
    token: Secret = Field(
        default=None,
        min_length=16,
        max_length=4096,
        repr=False,
        description="Bearer token every write must present (16–4096 printable characters, no"
        " spaces); None: writes are open and the server listens on loopback only. Only from"
        " the environment (ROVERTWIN_TOKEN), never a flag (flags show in process lists)",
    )
    cors_origins: Origins = Field(
        default=(),
        description="Browser origins allowed to call the API cross-origin"
        " (https://host[:port]); empty: same origin only. Comma-separated in the environment",
    )
    write_rate_per_s: Float = Field(
        default=20.0,
        gt=0.0,
        le=10000.0,
        validation_alias="ROVERTWIN_WRITE_RATE",
        description="Writes per second each client address may sustain; more get 429 [1/s]",
    )
    write_burst: Int = Field(
        default=40,
        ge=1,
        le=100000,
        description="Writes a client may send at once above the rate [1]",
    )
    fault_injection: Switch = Field(
        default=False,
        description="Serve POST /api/test/inject (tests only): huge forces, NaN controls…",
    )
    viewer: Switch = Field(
        default=True, description="Serve the live 3D view (viser on loopback, relayed at /viewer/)"
    )
    allowed_hosts: HostNames = Field(
        default=(),
        description="Host names the server answers to (Host header); empty: the bind"
        " address, localhost, 127.0.0.1 and ::1. Comma-separated in the environment",
    )
    trusted_proxies: Networks = Field(
        default=(),
        description="Proxies (IP addresses or CIDR networks) whose X-Forwarded-* headers are"
        " believed; empty: never. Comma-separated in the environment",
    )
    header_timeout_s: Float = Field(
        default=10.0,
        gt=0.0,
        le=600.0,
        description="Longest a client may take to send a request's headers, or between two"
        " parts of its body; a slower connection is closed (slow-client attacks) [s]",
    )
    campaign_workers: Int = Field(
        default=1,
        ge=1,
        le=MAX_CAMPAIGN_WORKERS,
        description="Local worker processes for the server's campaigns (niced; one leaves the"
        " live twin a core) [1]",
    )
    dask_scheduler: SchedulerAddress = Field(
        default=None,
        min_length=1,
        max_length=255,
        description="A Dask scheduler (tcp://HOST:PORT) the campaigns run on; None: a local"
        " cluster of campaign_workers processes",
    )

    def __init__(self, **values: Any) -> None:
        try:
            super().__init__(**values)
        except ValidationError as err:
            raise settings_error(err, {}) from None

    @classmethod
    def settings_customise_sources(
        cls,
        settings_cls: type[BaseSettings],
        init_settings: PydanticBaseSettingsSource,
        env_settings: PydanticBaseSettingsSource,
        dotenv_settings: PydanticBaseSettingsSource,
        file_secret_settings: PydanticBaseSettingsSource,
    ) -> tuple[PydanticBaseSettingsSource, ...]:
        """Only the given values: the environment is read by ``load_settings``."""
        return (init_settings,)

    @model_validator(mode="after")
    def _loopback_without_token(self) -> Settings:
        problem = _exposure(self.host, self.token)
        if problem is not None:
            raise ValueError(f"host: {problem}")
        return self

    def replace(self, **changes: Any) -> Settings:
        """A copy with ``changes``, checked like a new one."""
        return Settings(
            **{**{name: getattr(self, name) for name in Settings.model_fields}, **changes}
        )


_KEYS: Final[Mapping[str, KeyInfo]] = describe(Settings)


def setting_keys() -> dict[str, KeyInfo]:
    """Every setting by name, with its kind, range, unit and default."""
    return dict(_KEYS)


def env_name(name: str) -> str:
    """The environment variable of setting ``name`` (``ROVERTWIN_PORT``, ``ROVERTWIN_DB``)."""
    alias = Settings.model_fields[name].validation_alias
    return alias if isinstance(alias, str) else ENV_PREFIX + name.upper()


def host_names(settings: Settings) -> frozenset[str]:
    """The host names the server answers (``allowed_hosts`` or its default), lower case."""
    names = settings.allowed_hosts or (settings.host, "localhost", "127.0.0.1", "::1")
    return frozenset(n.strip("[]").lower() for n in names)


def is_loopback(host: str) -> bool:
    """Whether ``host`` names this machine only (``localhost``, 127.0.0.0/8, ``::1``)."""
    if host.lower() == "localhost":
        return True
    try:
        return ipaddress.ip_address(host.strip("[]")).is_loopback
    except ValueError:
        return False


def _exposure(host: str, token: str | None) -> str | None:
    """Without a token the server may listen on loopback only: the problem, or None."""
    if token is None and not is_loopback(host):
        return f"{host} is not a loopback address; set {env_name('token')} to serve other hosts"
    return None


def _where(source: str) -> str:
    return f" (from {source})" if source else ""


def settings_error(err: ValidationError, sources: Mapping[str, str]) -> SettingsError:
    """The first of pydantic's errors as a SettingsError naming the setting and its source."""
    first = err.errors(include_url=False)[0]
    name = dotted_key(first["loc"]).split(".")[0]
    text = explain(first, _KEYS, secret=name == "token")
    if not name:  # a check across settings names the one it refuses
        name, _, text = text.partition(": ")
    return SettingsError(f"{name}: {text}{_where(sources.get(name, ''))}", name)


class _Environment(EnvSettingsSource):
    """pydantic-settings' environment source reading a given mapping (``load_settings``'s
    ``environ``, the process environment when serving) instead of ``os.environ``, through
    the loading hook its own dotenv source overrides too.

    Names count as written in capitals (``ROVERTWIN_PORT``, as documented); the source
    compares them in lower case, so they are handed over lowered.
    """

    def __init__(self, environ: Mapping[str, str]) -> None:
        self._environ = {k.lower(): v for k, v in environ.items() if k == k.upper()}
        super().__init__(Settings)

    def _load_env_vars(self) -> Mapping[str, str | None]:
        return self._environ


def load_settings(
    environ: Mapping[str, str] | None = None,
    flags: Mapping[str, object] | None = None,
) -> Settings:
    """Settings from defaults, then ``ROVERTWIN_*`` variables in ``environ``, then ``flags``.

    ``flags`` maps setting names to values (None: not given); text values are parsed like
    environment variables. Unknown ``ROVERTWIN_*`` variables are ignored (other tools share
    the prefix); an unknown flag name is a programming error (ValueError).
    """
    by_alias = {env_name(name): name for name in Settings.model_fields}
    values: dict[str, object] = {}
    sources: dict[str, str] = {}
    for key, value in _Environment(environ or {})().items():
        name = by_alias.get(key, key)  # an aliased field comes back under its variable
        values[name], sources[name] = value, env_name(name)
    for name, value in (flags or {}).items():
        if name not in Settings.model_fields or name == "token":
            raise ValueError(f"unknown setting: {name}")
        if value is not None:
            values[name], sources[name] = value, "--" + name.replace("_", "-")
    try:
        return Settings.model_validate(values)
    except ValidationError as err:
        raise settings_error(err, sources) from None
