"""The one validation mechanism of the configuration: pydantic fields that carry their rules.

Every configurable value (a scenario key, a server setting) is a field of a frozen pydantic
model with its type, default, range (``ge``/``gt``/``le``/``lt`` on the field, or on the items
of a list) and unit (the description ends with ``[unit]``). This module describes such fields
(``describe``: dotted key → ``KeyInfo``) and turns pydantic's errors into the project's
one-line form, ``drive.speed_mps: 5 is outside [0, 2]``, naming the field by its dotted key.
"""

from __future__ import annotations

import math
import re
import types
from collections.abc import Iterator, Mapping
from dataclasses import dataclass
from typing import Annotated, Any, Final, Literal, Union, get_args, get_origin

import annotated_types as at
from pydantic import BaseModel, ConfigDict, Field
from pydantic.fields import FieldInfo
from pydantic_core import ErrorDetails, PydanticUndefined

SECTION_CONFIG: Final = ConfigDict(
    frozen=True, extra="forbid", strict=True, allow_inf_nan=False, validate_default=True
)
"""Scenario sections: immutable, unknown keys refused, no type coercion (``'0.3'`` and
``true`` are not numbers), NaN and ±inf refused, defaults checked like given values."""


class Section(BaseModel):
    """A table of a configuration file: frozen, strict, unknown keys refused."""

    model_config = SECTION_CONFIG


def quantity(
    default: Any,
    description: str,
    *,
    ge: float | None = None,
    gt: float | None = None,
    le: float | None = None,
    lt: float | None = None,
) -> Any:
    """A field with its default, range and a description ending in its unit (``[m/s]``)."""
    return Field(default, ge=ge, gt=gt, le=le, lt=lt, description=description)


def within(lo: float, hi: float) -> Any:
    """``Field`` metadata for a list's items: each within [lo, hi]."""
    return Field(ge=lo, le=hi)


Deg = Annotated[float, within(-360.0, 360.0)]
"""An angle in a file [deg], one turn either way."""

_UNIT = re.compile(r"\[([^\]]+)\]\s*$")

Kind = Literal["number", "integer", "text", "texts", "switch", "numbers", "number or numbers"]


@dataclass(frozen=True)
class KeyInfo:
    """What a configurable key accepts: its kind, range, unit, length and default."""

    key: str
    """The dotted name (``drive.speed_mps``)."""
    kind: Kind
    """number, integer, text, texts (a list), switch, numbers (a list), or number or numbers
    (one value or a list)."""
    lo: float | None
    hi: float | None
    lo_open: bool
    hi_open: bool
    unit: str
    """The unit from the description's trailing ``[…]`` (``1`` for pure numbers)."""
    length: int | None
    """A list's fixed length (``[x, y, z]`` → 3), or None."""
    text_length: tuple[int | None, int | None]
    """A text's shortest and longest length, None where unlimited."""
    default: object
    description: str

    @property
    def bounded(self) -> bool:
        """Whether a numeric key has both ends of its range."""
        return self.lo is not None and self.hi is not None

    @property
    def range_text(self) -> str:
        """``[lo, hi]``, ``(lo, hi]`` …, or empty for a key without a range."""
        if self.lo is None or self.hi is None:
            return ""
        left, right = "(" if self.lo_open else "[", ")" if self.hi_open else "]"
        return f"{left}{_number(self.lo)}, {_number(self.hi)}{right}"


def _metadata(tp: Any) -> Iterator[object]:
    """Constraint objects anywhere inside an annotation (``Annotated`` items, unions, lists)."""
    if get_origin(tp) is Annotated:
        base, *extra = get_args(tp)
        for item in extra:
            if isinstance(item, FieldInfo):
                yield from item.metadata
            else:
                yield item
        yield from _metadata(base)
        return
    for arg in get_args(tp):
        if arg is not Ellipsis:
            yield from _metadata(arg)


def _bounds(tp: Any, info: FieldInfo) -> tuple[float | None, float | None, bool, bool]:
    lo = hi = None
    lo_open = hi_open = False
    for item in [*info.metadata, *_metadata(tp)]:
        if isinstance(item, at.Ge):
            lo, lo_open = float(item.ge), False  # type: ignore[arg-type]
        elif isinstance(item, at.Gt):
            lo, lo_open = float(item.gt), True  # type: ignore[arg-type]
        elif isinstance(item, at.Le):
            hi, hi_open = float(item.le), False  # type: ignore[arg-type]
        elif isinstance(item, at.Lt):
            hi, hi_open = float(item.lt), True  # type: ignore[arg-type]
    return lo, hi, lo_open, hi_open


def _strip(tp: Any) -> Any:
    """The annotation without ``Annotated`` wrappers and without ``None`` in a union."""
    while get_origin(tp) is Annotated:
        tp = get_args(tp)[0]
    if get_origin(tp) in (Union, types.UnionType):
        args = [a for a in get_args(tp) if a is not type(None)]
        if len(args) == 1:
            return _strip(args[0])
    return tp


def _kind(tp: Any) -> tuple[Kind, int | None]:
    tp = _strip(tp)
    origin = get_origin(tp)
    if origin in (Union, types.UnionType):
        return "number or numbers", None
    if origin is tuple:
        args = get_args(tp)
        if _strip(args[0]) is str:
            return "texts", None
        fixed = None if len(args) == 2 and args[1] is Ellipsis else len(args)
        return "numbers", fixed
    if tp is bool:
        return "switch", None
    if tp is int:
        return "integer", None
    if tp is float:
        return "number", None
    if tp is str:
        return "text", None
    raise TypeError(f"no kind for a configuration field of type {tp!r}")


def section_of(info: FieldInfo) -> type[BaseModel] | None:
    """The model of a nested table field, or None for a value field."""
    tp = _strip(info.annotation)
    return tp if isinstance(tp, type) and issubclass(tp, BaseModel) else None


def _text_length(info: FieldInfo) -> tuple[int | None, int | None]:
    lo = next((m.min_length for m in info.metadata if isinstance(m, at.MinLen)), None)
    hi = next((m.max_length for m in info.metadata if isinstance(m, at.MaxLen)), None)
    return lo, hi


def describe(
    model: type[BaseModel], prefix: str = "", defaults: BaseModel | None = None
) -> dict[str, KeyInfo]:
    """Every value key of ``model`` (nested tables flattened to dotted keys), in file order.

    A key's default is its field's, or, inside a table whose default is built whole (the
    arm's waypoints), the value in that table's default (``defaults``)."""
    keys: dict[str, KeyInfo] = {}
    for name, info in model.model_fields.items():
        dotted = f"{prefix}{name}"
        nested = section_of(info)
        if nested is not None:
            inner = getattr(defaults, name) if defaults is not None else None
            if inner is None and not info.is_required():
                inner = info.get_default(call_default_factory=True, validated_data={})
            keys.update(describe(nested, f"{dotted}.", inner))
            continue
        kind, length = _kind(info.annotation)
        lo, hi, lo_open, hi_open = _bounds(info.annotation, info)
        text = info.description or ""
        unit = _UNIT.search(text)
        if defaults is not None:
            default = getattr(defaults, name)
        else:
            default = None if info.default is PydanticUndefined else info.default
        keys[dotted] = KeyInfo(
            key=dotted,
            kind=kind,
            lo=lo,
            hi=hi,
            lo_open=lo_open,
            hi_open=hi_open,
            unit=unit.group(1) if unit else "",
            length=length,
            text_length=_text_length(info),
            default=default,
            description=text,
        )
    return keys


def _number(value: float) -> str:
    """A number for a message: whole numbers in full (``16777216``), others with ``:g``."""
    return str(int(value)) if float(value).is_integer() and abs(value) < 1e15 else f"{value:g}"


def _value(value: object) -> str:
    """A refused value for a message: numbers (also as text) with ``:g``, else its repr."""
    if isinstance(value, str):
        try:
            return _number(float(value.strip()))
        except ValueError:
            return repr(value)[:40]
    if isinstance(value, bool) or not isinstance(value, int | float):
        return repr(value)[:40]
    return _number(value)


def dotted_key(loc: tuple[int | str, ...]) -> str:
    """An error location as a dotted key; union branch tags (not identifiers) are dropped."""
    return ".".join(str(p) for p in loc if isinstance(p, int) or str(p).isidentifier())


def field_key(dotted: str) -> str:
    """The dotted key without list indices (``arm.home_seed_deg.2`` → ``arm.home_seed_deg``)."""
    return ".".join(p for p in dotted.split(".") if not p.isdigit())


_TYPE_NOUNS: Final[Mapping[Kind, str]] = {
    "number": "a number",
    "integer": "an integer",
    "text": "text",
    "texts": "a comma-separated list",
    "switch": "0 or 1",
    "numbers": "a list of numbers",
    "number or numbers": "a number or a list of numbers",
}


def explain(error: ErrorDetails, keys: Mapping[str, KeyInfo], secret: bool = False) -> str:
    """One error as a sentence without the key (``5 is outside [0, 2]``); never pydantic's
    own wording. ``secret``: the value is never shown."""
    kind, value = error["type"], error.get("input")
    dotted = dotted_key(error["loc"])
    info = keys.get(field_key(dotted))
    shown = "it" if secret else _value(value)
    ctx = error.get("ctx") or {}
    if kind == "extra_forbidden":
        return "unknown key"
    if kind == "missing":
        return "missing"
    if kind == "value_error" and "error" in ctx:
        return str(ctx["error"])
    if kind == "finite_number":
        return f"must be finite, got {shown}"
    if kind in ("greater_than", "greater_than_equal", "less_than", "less_than_equal"):
        if info is not None and info.bounded:
            return f"{shown} is outside {info.range_text}"
        bound = _one_bound(ctx)
        return f"must be {bound}" if secret else f"must be {bound}, got {shown}"
    if kind in ("model_type", "model_attributes_type", "dict_type"):
        return "expected a table"
    if kind in ("too_short", "too_long"):
        got = ctx.get("actual_length")
        if info is not None and info.length:
            return f"expected {info.length} values, got {got}"
        if kind == "too_short":
            return f"expected at least {ctx.get('min_length')} value(s), got {got}"
        return f"expected at most {ctx.get('max_length')} values, got {got}"
    if kind in ("string_too_short", "string_too_long"):
        if kind == "string_too_short" and ctx.get("min_length") == 1:
            return "must not be empty"
        lo, hi = info.text_length if info is not None else (None, None)
        has = f" (it has {len(value)})" if isinstance(value, str) else ""
        return f"must be {lo} to {hi} characters long{has}"
    if kind in ("tuple_type", "list_type"):
        return f"expected a list, got {type(value).__name__}"
    if kind in ("float_type", "float_parsing", "int_type", "int_parsing", "int_from_float"):
        noun = "an integer" if kind.startswith("int") else "a number"
        got = shown if isinstance(value, str | float) and not secret else type(value).__name__
        return f"expected {noun}, got {got}"
    if kind in ("string_type", "bool_type", "bool_parsing"):
        noun = _TYPE_NOUNS[info.kind] if info is not None else "another type"
        return f"expected {noun}, got {type(value).__name__}"
    return "not a usable value"


def _one_bound(ctx: Mapping[str, Any]) -> str:
    """``≥ 0``, ``< 5`` …: the bound pydantic reports (``within range`` without one)."""
    for name, text in (("ge", "≥ {}"), ("gt", "> {}"), ("le", "≤ {}"), ("lt", "< {}")):
        if name in ctx:
            return text.format(f"{ctx[name]:g}")
    return "within range"


def degree_default(rad: float) -> float:
    """A run-time default in radians as the file's degrees, rounded for reading (a key left
    out keeps the run-time value itself)."""
    return round(math.degrees(rad), 9)


def degrees_default(rad: float | tuple[float, ...]) -> float | tuple[float, ...]:
    """``degree_default`` of one value or of each in a tuple."""
    return tuple(degree_default(v) for v in rad) if isinstance(rad, tuple) else degree_default(rad)
