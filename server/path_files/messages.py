"""Wording helpers for the one-line :class:`PathError` messages."""

from __future__ import annotations

from typing import Any, Final

_PREVIEW_CHARS: Final = 40


def display(path: str) -> str:
    """Show a file name in a message: as given, or quoted if it holds odd characters."""
    return path if path.isprintable() else repr(path)


def preview(value: Any) -> str:
    """repr() of a value, shortened for a message."""
    text = repr(value)
    if len(text) > _PREVIEW_CHARS:
        return text[: _PREVIEW_CHARS - 3] + "..."
    return text


def reason(exc: BaseException) -> str:
    """One short line describing an exception from a parser."""
    lines = str(exc).splitlines()
    text = lines[0] if lines else ""
    text = text if len(text) <= 100 else text[:97] + "..."
    return f"{type(exc).__name__}: {text}" if text else type(exc).__name__


def type_name(value: Any) -> str:
    """'a dict', 'an int', ... for messages."""
    name = type(value).__name__
    return f"an {name}" if name[:1].lower() in "aeiou" else f"a {name}"
