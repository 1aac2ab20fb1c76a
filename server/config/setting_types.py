"""What each kind of server setting accepts: the value types of ``Settings``' fields.

Each type is an ``Annotated`` pydantic type with its parsing (environment text, flags) and
its check; a failed check raises ``ValueError`` with the message a user reads after the
setting's name (``port: 70000 is outside [1, 65535] (from --port)``).
"""

from __future__ import annotations

import ipaddress
from typing import Annotated, Final

from pydantic import AfterValidator, BeforeValidator
from pydantic_settings import NoDecode

_TRUE: Final = frozenset({"1", "true", "yes", "on"})
_FALSE: Final = frozenset({"0", "false", "no", "off"})


def _number(value: object) -> object:
    """Text is parsed by the field's type; a bool is not a number."""
    if isinstance(value, bool):
        raise ValueError("expected a number, got bool")
    return value


def _switch(value: object) -> bool:
    """0/1, true/false, yes/no, on/off (any case, spaces around) or a bool."""
    if isinstance(value, bool):
        return value
    if isinstance(value, str):
        word = value.strip().lower()
        if word in _TRUE or word in _FALSE:
            return word in _TRUE
        raise ValueError(f"expected 0 or 1, got {value[:20]!r}")
    raise ValueError(f"expected 0 or 1, got {type(value).__name__}")


def _text(value: str) -> str:
    if not value.strip():
        raise ValueError("must not be empty")
    if not value.isprintable():
        raise ValueError("not a usable value")
    return value


def _host(value: str) -> str:
    if any(c.isspace() for c in value):
        raise ValueError("must not contain spaces")
    return value


def _secret(value: object) -> object:
    """A token is printable ASCII without spaces; the messages never hold the value."""
    if not isinstance(value, str):
        return value
    if not value.strip():
        raise ValueError("must not be empty (unset it to serve without one)")
    if not value.isprintable() or any(c.isspace() for c in value) or not value.isascii():
        raise ValueError("must be printable ASCII without spaces")
    return value


def _items(value: object) -> object:
    """A comma-separated text (environment, flags) as a tuple of its non-empty parts."""
    if isinstance(value, str):
        return tuple(part.strip() for part in value.split(",") if part.strip())
    return value


def _short_list(value: tuple[str, ...]) -> tuple[str, ...]:
    if sum(len(v) + 1 for v in value) > 4096:
        raise ValueError("longer than 4096 characters")
    return value


def _origin(value: str) -> str:
    """``http(s)://host[:port]``, without paths or wildcards."""
    scheme, sep, rest = value.partition("://")
    ok = (
        sep
        and scheme in ("http", "https")
        and rest
        and "/" not in rest
        and "*" not in rest
        and rest.isprintable()
        and not any(c.isspace() for c in rest)
    )
    if not ok:
        raise ValueError(f"{value[:80]!r} is not an origin like https://host:port")
    return value


def _host_name(value: str) -> str:
    """A host name or IP literal as a ``Host`` header names it (``*.example.org`` allowed)."""
    name = value.removeprefix("*.")
    ok = (
        0 < len(name) <= 253
        and name.isascii()
        and all(c.isalnum() or c in "-.:[]" for c in name)
        and not name.startswith(("-", "."))
    )
    if not ok:
        raise ValueError(f"{value[:80]!r} is not a host name")
    return value.lower()


def _network(value: str) -> str:
    """An IP address or a CIDR network (``10.0.0.0/8``, ``::1``)."""
    try:
        ipaddress.ip_network(value, strict=False)
    except ValueError:
        raise ValueError(f"{value[:80]!r} is not an IP address or network") from None
    return value


def checked_scheduler_address(value: str | None) -> str | None:
    """A Dask scheduler address ``tcp://HOST:PORT`` (or ``tls://``), or None (blank);
    ValueError naming what is wrong otherwise. The one check of the server's setting and of
    ``rovertwin campaign --scheduler``."""
    if value is None or not value.strip():
        return None
    scheme, sep, rest = value.strip().partition("://")
    host, colon, port = rest.rpartition(":")
    if not sep or scheme not in ("tcp", "tls") or not colon or not host or not port.isdigit():
        raise ValueError(f"expected tcp://HOST:PORT, got {value[:60]!r}")
    if not 1 <= int(port) <= 65535:
        raise ValueError(f"port {port} is outside [1, 65535]")
    return value.strip()


Int = Annotated[int, BeforeValidator(_number)]
Float = Annotated[float, BeforeValidator(_number)]
Switch = Annotated[bool, BeforeValidator(_switch)]
Text = Annotated[str, AfterValidator(_text)]

Origins = Annotated[
    tuple[Annotated[str, AfterValidator(_origin)], ...],
    NoDecode,
    BeforeValidator(_items),
    AfterValidator(_short_list),
]
"""Browser origins; comma-separated in the environment."""
HostNames = Annotated[
    tuple[Annotated[str, AfterValidator(_host_name)], ...],
    NoDecode,
    BeforeValidator(_items),
    AfterValidator(_short_list),
]
"""Host names; comma-separated in the environment."""
Networks = Annotated[
    tuple[Annotated[str, AfterValidator(_network)], ...],
    NoDecode,
    BeforeValidator(_items),
    AfterValidator(_short_list),
]
"""IP addresses or CIDR networks; comma-separated in the environment."""
HostText = Annotated[Text, AfterValidator(_host)]
"""A listening address: text without spaces."""
Secret = Annotated[str | None, BeforeValidator(_secret)]
"""The access token (printable ASCII, no spaces), or None."""
SchedulerAddress = Annotated[str | None, AfterValidator(checked_scheduler_address)]
"""A Dask scheduler address, or None."""
