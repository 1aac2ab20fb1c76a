"""Desired-path input: waypoint lists from CSV/TXT, JSON and MATLAB ``.mat`` files.

A path is an ordered list of X-Y waypoints [m] in world coordinates (x east, y north).
Every loader ends in :func:`validate_waypoints`, and every failure (a missing, oversized,
malformed or hostile file, or a bad waypoint) is raised as :class:`PathError`, whose message
is one line that names the file.

MAT-files are read with ``scipy.io.loadmat``.  scipy's compiled MAT v5 reader trusts the
file: an unknown data-type code makes it read outside a C array (the process segfaults),
deeply nested cells overflow the C stack, and claimed dimensions size allocations before
any data is read.  :class:`_Mat5Scanner` therefore walks every v5 file first, following the
exact byte positions scipy will read, and refuses such files before scipy sees them.
"""

from __future__ import annotations

import codecs
import io
import json
import math
import numbers
import os
import re
import stat
import struct
import warnings
import zlib
from collections.abc import Sequence
from typing import Any, Final

import numpy as np
import scipy.io
import scipy.sparse
from numpy.typing import ArrayLike, NDArray
from scipy.io.matlab import mat_struct

__all__ = [
    "DEFAULT_MAX_BYTES",
    "DEFAULT_MAX_POINTS",
    "MIN_SEPARATION_M",
    "SUPPORTED_SUFFIXES",
    "PathError",
    "dump_path_csv",
    "load_path_file",
    "validate_waypoints",
]

DEFAULT_MAX_POINTS: Final = 10_000
"""Default upper bound on the number of waypoints in a path."""

DEFAULT_MAX_BYTES: Final = 16 * 2**20
"""Default upper bound on the size of a path file [bytes]."""

MIN_SEPARATION_M: Final = 1e-6
"""Consecutive waypoints closer than this [m] are refused as repeats."""

SUPPORTED_SUFFIXES: Final = (".csv", ".txt", ".json", ".mat")
"""File-name suffixes :func:`load_path_file` understands (compared case-insensitively)."""

_PREVIEW_CHARS: Final = 40

# A number as written in a CSV/TXT file, including MATLAB's NaN / Inf spellings (which
# validate_waypoints then refuses with the waypoint's index).
_NUMBER: Final = re.compile(
    r"[+-]?(?:(?:\d+(?:\.\d*)?|\.\d+)(?:[eE][+-]?\d+)?|nan|inf(?:inity)?)", re.IGNORECASE
)
# A header name for the x or y column: x, x_m, xm, x[m], x(m) (any case).
_AXIS_NAME: Final = re.compile(r"([xy])(?:_?m|\[m\]|\(m\))?", re.IGNORECASE)

_HDF5_SIGNATURE: Final = b"\x89HDF\r\n\x1a\n"
_MAT73_MESSAGE: Final = "MATLAB v7.3 (HDF5) files are not supported; save with -v7"

# MAT v5 data-element types (mi*) and array classes (mx*), as scipy's reader uses them.
_MI_INT32: Final = 5
_MI_UINT32: Final = 6
_MI_MATRIX: Final = 14
_MI_COMPRESSED: Final = 15
_MI_NUMERIC: Final = frozenset({1, 2, 3, 4, 5, 6, 7, 9, 12, 13, 16, 17, 18})
_MI_CHAR: Final = frozenset({1, 2, 4, 16, 17, 18})
_MX_CELL: Final = 1
_MX_STRUCT: Final = 2
_MX_OBJECT: Final = 3
_MX_CHAR: Final = 4
_MX_SPARSE: Final = 5
_MX_NUMERIC: Final = range(6, 16)
_MX_FUNCTION: Final = 16
_MX_OPAQUE: Final = 17

_MAT_MAX_DEPTH: Final = 64  # nesting of cells/structs
_MAT_MAX_NESTED: Final = 1 << 18  # cell elements + struct elements/fields, per file
_MAT_MAX_BLANK_CHARS: Final = 1 << 16  # a char array may claim this many chars with no data
_MAT_INFLATE_FACTOR: Final = 8  # compressed variables may inflate to 8 x max_bytes in total


class PathError(ValueError):
    """A desired path could not be read, or is not a valid path.

    Attributes:
        message: the reason, one line; also ``str(err)``.
        field: what was wrong: ``"file"`` (finding, reading or parsing the file, choosing
            the variable in a .mat) or ``"waypoints"`` (the waypoint values); may be None.
        index: 0-based index of the offending waypoint, where there is one.
    """

    def __init__(self, message: str, field: str | None = None, index: int | None = None) -> None:
        """Store the reason, flattened to a single line."""
        one_line = " ".join(message.splitlines())
        super().__init__(one_line)
        self.message = one_line
        self.field = field
        self.index = index

    def __str__(self) -> str:
        """Return the one-line message."""
        return self.message


# --------------------------------------------------------------------------- validation


def validate_waypoints(
    points: ArrayLike, *, max_points: int = DEFAULT_MAX_POINTS
) -> NDArray[np.float64]:
    """Check a waypoint list and return it as a fresh (N, 2) float64 array [m].

    Each row must hold 2 numbers (x, y) or 3 (x, y, z); z is checked, then dropped.
    Refused, with :class:`PathError`: non-numeric values (booleans are not numbers), wrong
    shapes, NaN or infinite values, fewer than 2 or more than ``max_points`` waypoints, and
    consecutive waypoints closer than :data:`MIN_SEPARATION_M`.  Where a single waypoint
    is at fault, ``err.index`` is its 0-based index.
    """
    if max_points < 2:
        raise ValueError(f"max_points must be at least 2, got {max_points}")
    rows = _point_rows(points, max_points)
    _check_finite(rows)
    xy = rows[:, :2].copy()
    _check_no_repeats(xy)
    return xy


def _point_rows(points: ArrayLike, max_points: int) -> NDArray[np.float64]:
    """Convert waypoints to an (N, 2) or (N, 3) float64 array, checking types and counts."""
    if isinstance(points, np.ndarray):
        return _rows_from_array(points, max_points)
    if isinstance(points, Sequence) and not isinstance(points, str | bytes | bytearray):
        return _rows_from_sequence(points, max_points)
    if hasattr(points, "__array__"):
        try:
            array = np.asarray(points)
        except (TypeError, ValueError) as exc:
            raise PathError(
                f"waypoints could not be read as an array ({exc})", "waypoints"
            ) from exc
        return _rows_from_array(array, max_points)
    raise PathError(
        f"waypoints must be a list of [x, y] or [x, y, z] rows, got {_type_name(points)}",
        "waypoints",
    )


def _rows_from_array(array: NDArray[Any], max_points: int) -> NDArray[np.float64]:
    """Check a NumPy array of waypoints and return a float64 copy."""
    if array.ndim == 0:
        raise PathError(
            "waypoints must be a list of [x, y] or [x, y, z] rows, got a scalar", "waypoints"
        )
    if array.dtype.kind == "O":
        return _rows_from_sequence(array.tolist(), max_points)
    if array.dtype.kind == "b":
        raise PathError("waypoints must be numbers, not booleans", "waypoints")
    if array.dtype.kind == "c":
        raise PathError("waypoints must be real numbers, not complex", "waypoints")
    if array.dtype.kind not in "iuf":
        raise PathError(f"waypoints must be numbers, got values of type {array.dtype}", "waypoints")
    if array.size == 0:
        _check_count(0, max_points)
    if array.ndim != 2 or array.shape[1] not in (2, 3):
        raise PathError(
            f"waypoints must have shape (N, 2) or (N, 3), got {tuple(array.shape)}", "waypoints"
        )
    _check_count(array.shape[0], max_points)
    with np.errstate(over="ignore", invalid="ignore"):
        return array.astype(np.float64)


def _rows_from_sequence(seq: Sequence[Any], max_points: int) -> NDArray[np.float64]:
    """Check a list of rows element by element (so a bool or a string is never coerced)."""
    _check_count(len(seq), max_points)
    rows = np.zeros((len(seq), 3), dtype=np.float64)
    width = 2
    for i, row in enumerate(seq):
        values = _row_values(row, i)
        rows[i, : len(values)] = values
        width = max(width, len(values))
    return rows[:, :width]


def _row_values(row: Any, index: int) -> list[float]:
    """Return the 2 or 3 numbers of one waypoint row."""
    if isinstance(row, np.ndarray):
        row = row.tolist()
    if not isinstance(row, Sequence) or isinstance(row, str | bytes | bytearray):
        raise PathError(
            f"waypoint {index} must be a list of 2 or 3 numbers, got {_type_name(row)}",
            "waypoints",
            index,
        )
    if len(row) not in (2, 3):
        raise PathError(
            f"waypoint {index} has {len(row)} values; expected 2 (x, y) or 3 (x, y, z)",
            "waypoints",
            index,
        )
    return [_real(value, index) for value in row]


def _real(value: Any, index: int) -> float:
    """Return a waypoint coordinate as float; booleans and non-numbers are refused."""
    if isinstance(value, bool | np.bool_):
        raise PathError(
            f"waypoint {index}: {value!r} is a boolean, not a number", "waypoints", index
        )
    if not isinstance(value, numbers.Real):
        raise PathError(f"waypoint {index}: {_preview(value)} is not a number", "waypoints", index)
    try:
        return float(value)
    except (OverflowError, TypeError, ValueError):
        raise PathError(
            f"waypoint {index}: {_preview(value)} is out of range", "waypoints", index
        ) from None


def _check_count(count: int, max_points: int) -> None:
    """Refuse fewer than 2 or more than ``max_points`` waypoints."""
    if count < 2:
        raise PathError(f"a path needs at least 2 waypoints, got {count}", "waypoints")
    if count > max_points:
        raise PathError(f"a path may have at most {max_points} waypoints, got {count}", "waypoints")


def _check_finite(rows: NDArray[np.float64]) -> None:
    """Refuse NaN and ±inf, naming the first waypoint that holds one."""
    finite = np.isfinite(rows)
    if finite.all():
        return
    index = int(np.flatnonzero(~finite.all(axis=1))[0])
    axis = int(np.flatnonzero(~finite[index])[0])
    raise PathError(
        f"waypoint {index}: {'xyz'[axis]} is {rows[index, axis]} "
        "(NaN and infinity are not allowed)",
        "waypoints",
        index,
    )


def _check_no_repeats(xy: NDArray[np.float64]) -> None:
    """Refuse consecutive waypoints closer than MIN_SEPARATION_M, naming the repeat."""
    with np.errstate(over="ignore", invalid="ignore"):
        steps = np.hypot(np.diff(xy[:, 0]), np.diff(xy[:, 1]))
    close = np.flatnonzero(steps < MIN_SEPARATION_M)
    if close.size:
        index = int(close[0]) + 1
        raise PathError(
            f"waypoint {index} repeats waypoint {index - 1} (closer than "
            f"{MIN_SEPARATION_M:g} m); remove the duplicate",
            "waypoints",
            index,
        )


# --------------------------------------------------------------------------- loading


def load_path_file(
    spec: str | os.PathLike[str], *, max_bytes: int = DEFAULT_MAX_BYTES
) -> NDArray[np.float64]:
    """Read a desired path from a file and return it as a validated (N, 2) array [m].

    ``spec`` is a file path; for a .mat it may end in ``:NAME`` to choose the struct or
    matrix variable (``FILE.mat:NAME``).  The format follows the suffix (case-insensitive):
    .csv/.txt, .json or .mat.  The file may be at most ``max_bytes`` long (checked before it
    is read).  Every failure raises :class:`PathError` with a one-line message naming the
    file; the result has passed :func:`validate_waypoints` with its defaults.
    """
    if max_bytes < 1:
        raise ValueError(f"max_bytes must be positive, got {max_bytes}")
    path, name = _split_spec(spec)
    where = _display(path)
    suffix = os.path.splitext(path)[1].lower()
    if suffix not in SUPPORTED_SUFFIXES:
        raise PathError(
            f"{where}: unsupported file type {suffix or '(no suffix)'!r}; "
            f"expected one of {', '.join(SUPPORTED_SUFFIXES)}",
            "file",
        )
    data = _read_file(path, where, max_bytes)
    if suffix == ".mat":
        return _load_mat(data, where, name, max_bytes)
    text = _decode_text(data, where)
    if suffix == ".json":
        return _validated(_parse_json(text, where), where)
    rows, lines = _parse_table(text, where)
    return _validated(rows, where, lines)


def dump_path_csv(points: ArrayLike, path: str | os.PathLike[str]) -> None:
    """Write a path as CSV with an ``x_m,y_m`` header, exactly as :func:`load_path_file` reads it.

    The points are validated first; floats are written with ``repr`` so they read back
    bit-for-bit.  Failures (invalid points, an unwritable file) raise :class:`PathError`.
    """
    xy = validate_waypoints(points)
    lines = ["x_m,y_m"] + [f"{x!r},{y!r}" for x, y in xy.tolist()]
    try:
        with open(path, "w", encoding="utf-8", newline="\n") as fh:
            fh.write("\n".join(lines) + "\n")
    except (OSError, ValueError) as exc:
        reason = exc.strerror if isinstance(exc, OSError) and exc.strerror else str(exc)
        raise PathError(
            f"{_display(os.fspath(path))}: cannot be written ({reason})", "file"
        ) from exc


def _split_spec(spec: str | os.PathLike[str]) -> tuple[str, str | None]:
    """Split ``FILE.mat:NAME`` into (file, name); anything else is (file, None).

    Only the last ':' splits, and only when what precedes it ends in ``.mat``, so Windows
    drive letters and directories with colons are left alone.
    """
    try:
        text = os.fspath(spec)
    except TypeError:
        raise PathError(
            f"a path file must be named by a string, got {_type_name(spec)}", "file"
        ) from None
    if not isinstance(text, str):
        raise PathError("a path file must be named by a string, not bytes", "file")
    head, colon, name = text.rpartition(":")
    if not colon or not head.lower().endswith(".mat"):
        return text, None
    if not name.strip():
        raise PathError(f"{_display(head)}: no variable name after ':'", "file")
    return head, name.strip()


def _validated(raw: Any, where: str, lines: Sequence[int] | None = None) -> NDArray[np.float64]:
    """Run validate_waypoints, prefixing errors with the file (and the line, for tables)."""
    try:
        return validate_waypoints(raw)
    except PathError as err:
        line = ""
        if lines is not None and err.index is not None and err.index < len(lines):
            line = f"line {lines[err.index]}: "
        raise PathError(f"{where}: {line}{err.message}", err.field, err.index) from None


def _read_file(path: str, where: str, max_bytes: int) -> bytes:
    """Read a regular file of at most ``max_bytes`` bytes, checking the size first."""
    if os.path.isdir(path):
        raise PathError(f"{where}: is a directory, not a file", "file")
    flags = os.O_RDONLY | getattr(os, "O_BINARY", 0) | getattr(os, "O_NONBLOCK", 0)
    try:
        fd = os.open(path, flags)  # non-blocking, so a FIFO cannot hang the open
        with open(fd, "rb") as fh:
            info = os.fstat(fh.fileno())
            if not stat.S_ISREG(info.st_mode):
                raise PathError(f"{where}: is not a regular file", "file")
            if info.st_size > max_bytes:
                raise _too_large(where, info.st_size, max_bytes)
            data = fh.read(max_bytes + 1)
    except FileNotFoundError:
        raise PathError(f"{where}: no such file", "file") from None
    except IsADirectoryError:
        raise PathError(f"{where}: is a directory, not a file", "file") from None
    except PermissionError:
        raise PathError(f"{where}: cannot be read (permission denied)", "file") from None
    except OSError as exc:
        raise PathError(f"{where}: cannot be read ({exc.strerror or exc})", "file") from None
    except ValueError as exc:  # e.g. an embedded NUL character in the name
        raise PathError(f"{where}: is not a valid file name ({exc})", "file") from None
    if len(data) > max_bytes:
        raise _too_large(where, len(data), max_bytes)
    if not data:
        raise PathError(f"{where}: is empty", "file")
    return data


def _too_large(where: str, size: int, max_bytes: int) -> PathError:
    """Build the error for a file over the size limit."""
    return PathError(f"{where}: is {size} bytes; the limit is {max_bytes} bytes", "file")


def _decode_text(data: bytes, where: str) -> str:
    """Decode a CSV/TXT/JSON file: UTF-8 (optional BOM), or UTF-16 when it has a BOM."""
    utf16 = data.startswith((codecs.BOM_UTF16_LE, codecs.BOM_UTF16_BE))
    try:
        text = data.decode("utf-16" if utf16 else "utf-8-sig")
    except UnicodeDecodeError as exc:
        raise PathError(
            f"{where}: is not UTF-8 text (undecodable byte at offset {exc.start})", "file"
        ) from None
    if "\x00" in text:
        raise PathError(f"{where}: is not a text file (it contains NUL characters)", "file")
    return text


# --------------------------------------------------------------------------- CSV / TXT


def _parse_table(text: str, where: str) -> tuple[list[list[float]], list[int]]:
    """Parse ``x,y[,z]`` rows; return the rows and each row's 1-based line number.

    Blank lines and ``#`` comments are skipped.  A first row with no number in it is a
    header; if it names x and y columns (x, x_m, x[m], ...), those columns are used.
    """
    header: list[str] | None = None
    columns: tuple[int, int] | None = None
    rows: list[list[float]] = []
    lines: list[int] = []
    for lineno, raw in enumerate(text.splitlines(), start=1):
        fields = _split_fields(raw)
        if not fields:
            continue
        if header is None and not rows and not any(_NUMBER.fullmatch(f) for f in fields):
            header = fields
            columns = _named_columns(fields)
            continue
        if len(rows) == DEFAULT_MAX_POINTS:
            raise PathError(
                f"{where}: a path may have at most {DEFAULT_MAX_POINTS} waypoints, got more",
                "waypoints",
            )
        rows.append(_table_row(fields, header, columns, lineno, where, len(rows)))
        lines.append(lineno)
    if not rows:
        detail = "has a header but no waypoints" if header else "holds no waypoints"
        raise PathError(f"{where}: {detail}", "waypoints")
    return rows, lines


def _split_fields(raw: str) -> list[str]:
    """Split one line on ';', else ',', else whitespace; drop comments and trailing empties."""
    line = raw.split("#", 1)[0].strip()
    if not line:
        return []
    separator = ";" if ";" in line else "," if "," in line else None
    fields = [_unquote(field.strip()) for field in line.split(separator)]
    while fields and not fields[-1]:
        fields.pop()
    return fields


def _unquote(field: str) -> str:
    """Remove one pair of surrounding quotes, as spreadsheet exports write them."""
    if len(field) >= 2 and field[0] == field[-1] and field[0] in "\"'":
        return field[1:-1].strip()
    return field


def _named_columns(header: list[str]) -> tuple[int, int] | None:
    """Return the (x, y) column indices a header names, or None if it names neither pair."""
    found: dict[str, int] = {}
    for column, name in enumerate(header):
        match = _AXIS_NAME.fullmatch(name.replace(" ", ""))
        if match:
            found.setdefault(match.group(1).lower(), column)
    if "x" in found and "y" in found:
        return found["x"], found["y"]
    return None


def _table_row(
    fields: list[str],
    header: list[str] | None,
    columns: tuple[int, int] | None,
    lineno: int,
    where: str,
    index: int,
) -> list[float]:
    """Parse the numbers of one data row."""
    if header is not None and columns is not None:
        if len(fields) != len(header):
            raise PathError(
                f"{where}: line {lineno}: {len(fields)} values but the header has "
                f"{len(header)} columns",
                "waypoints",
                index,
            )
        fields = [fields[columns[0]], fields[columns[1]]]
    elif len(fields) not in (2, 3):
        raise PathError(
            f"{where}: line {lineno}: {len(fields)} values; expected 2 (x, y) or 3 (x, y, z)",
            "waypoints",
            index,
        )
    return [_table_number(field, lineno, where, index) for field in fields]


def _table_number(token: str, lineno: int, where: str, index: int) -> float:
    """Parse one CSV/TXT number (NaN/Inf spellings included; validation refuses them)."""
    if _NUMBER.fullmatch(token):
        return float(token)
    what = "empty value" if not token else f"{_preview(token)} is not a number"
    hint = " (use '.' as the decimal separator)" if "," in token else ""
    raise PathError(f"{where}: line {lineno}: {what}{hint}", "waypoints", index)


# --------------------------------------------------------------------------- JSON


class _JsonNumberError(ValueError):
    """Internal: a JSON number that is NaN, infinite or overflows to infinity."""


def _reject_constant(token: str) -> Any:
    """json parse_constant hook: NaN, Infinity and -Infinity are not JSON numbers."""
    raise _JsonNumberError(f"{token} is not a valid JSON number (NaN and Infinity are not allowed)")


def _finite_number(token: str) -> float:
    """json parse_float/parse_int hook: refuse numbers that overflow to infinity."""
    value = float(token)
    if not math.isfinite(value):
        raise _JsonNumberError(f"the number {_preview(token)} is out of range")
    return value


def _parse_json(text: str, where: str) -> Any:
    """Parse a JSON path document and return its waypoint rows (not yet validated)."""
    try:
        document = json.loads(
            text,
            parse_constant=_reject_constant,
            parse_float=_finite_number,
            parse_int=_finite_number,
        )
    except _JsonNumberError as exc:
        raise PathError(f"{where}: {exc}", "file") from None
    except json.JSONDecodeError as exc:
        raise PathError(
            f"{where}: invalid JSON: {exc.msg} at line {exc.lineno} column {exc.colno}", "file"
        ) from None
    except RecursionError:
        raise PathError(f"{where}: invalid JSON (nested too deeply)", "file") from None
    except ValueError as exc:
        raise PathError(f"{where}: invalid JSON ({_reason(exc)})", "file") from None
    return _json_waypoints(document, where)


def _json_waypoints(document: Any, where: str) -> Any:
    """Return the rows of a JSON path document.

    Accepted: ``[[x, y], ...]``, ``[{"x": .., "y": ..}, ...]``, ``{"waypoints": [...]}`` and
    ``{"x": [...], "y": [...]}`` (MATLAB's ``jsonencode`` of a struct).
    """
    if isinstance(document, dict):
        if "waypoints" in document:
            document = document["waypoints"]
        elif "x" in document and "y" in document:
            return _json_columns(document["x"], document["y"], where)
        else:
            raise PathError(
                f"{where}: a JSON object needs a 'waypoints' list (or 'x' and 'y' lists)", "file"
            )
    if not isinstance(document, list):
        raise PathError(
            f"{where}: expected a JSON list of waypoints, got {_json_type(document)}", "file"
        )
    if len(document) > DEFAULT_MAX_POINTS:
        return document  # validate_waypoints reports the count
    return [
        _json_point(point, i, where) if isinstance(point, dict) else point
        for i, point in enumerate(document)
    ]


def _json_point(point: dict[str, Any], index: int, where: str) -> list[Any]:
    """Return [x, y] of a waypoint object (keys x/y or x_m/y_m; others are ignored)."""
    coords = []
    for axis in ("x", "y"):
        key = axis if axis in point else f"{axis}_m"
        if key not in point:
            raise PathError(f"{where}: waypoint {index} has no {axis!r} key", "waypoints", index)
        coords.append(point[key])
    return coords


def _json_columns(xs: Any, ys: Any, where: str) -> list[list[Any]]:
    """Zip {"x": [...], "y": [...]} (MATLAB's jsonencode of a struct) into rows."""
    xs = xs if isinstance(xs, list) else [xs]
    ys = ys if isinstance(ys, list) else [ys]
    if len(xs) != len(ys):
        raise PathError(f"{where}: 'x' has {len(xs)} values but 'y' has {len(ys)}", "waypoints")
    return [[x, y] for x, y in zip(xs, ys, strict=True)]


def _json_type(value: Any) -> str:
    """Name a JSON value's type for a message."""
    if value is None:
        return "null"
    if isinstance(value, bool):
        return "a boolean"
    if isinstance(value, str):
        return "a string"
    if isinstance(value, float):
        return "a number"
    return _type_name(value)


# --------------------------------------------------------------------------- MAT


def _load_mat(data: bytes, where: str, name: str | None, max_bytes: int) -> NDArray[np.float64]:
    """Load a MAT-file's path: the variable ``name``, or its only path-like variable."""
    version = _mat_version(data)
    if version == 73:
        raise PathError(f"{where}: {_MAT73_MESSAGE}", "file")
    if version == 0:
        raise PathError(f"{where}: is not a MATLAB MAT-file (unrecognised header)", "file")
    logical: frozenset[str] = frozenset()
    if version == 5:
        try:
            logical = _Mat5Scanner(data, _MAT_INFLATE_FACTOR * max_bytes).scan()
        except _MatFormatError as exc:
            raise PathError(f"{where}: is not a readable MAT-file ({exc})", "file") from None
    variables = _loadmat(data, where)
    _mark_logical(variables, logical)
    if name is None:
        name = _choose_variable(variables, where)
    elif name not in variables:
        raise PathError(f"{where}: has no variable {name!r}; {_available(variables)}", "file")
    return _validated(_mat_points(variables[name], f"{where}:{name}"), f"{where}:{name}")


def _mat_version(data: bytes) -> int:
    """Return 4, 5 or 73 for MAT v4, v5/v7 and v7.3 (HDF5) files, 0 if unrecognised."""
    if data.startswith(_HDF5_SIGNATURE):
        return 73
    if len(data) >= 4 and 0 in data[:4]:
        return 4  # scipy's rule: a v4 header has a zero among its first 4 bytes
    if len(data) < 128:
        return 0
    major = data[125] if data[126] == ord("I") else data[124]
    if major == 2 or (data[512:520] == _HDF5_SIGNATURE and data.startswith(b"MATLAB 7.3")):
        return 73
    return 5 if major == 1 else 0


def _loadmat(data: bytes, where: str) -> dict[str, Any]:
    """Run scipy.io.loadmat on the bytes; its errors and warnings never escape."""
    try:
        with warnings.catch_warnings(), np.errstate(all="ignore"):
            warnings.simplefilter("ignore")
            contents = scipy.io.loadmat(
                io.BytesIO(data),
                struct_as_record=False,
                squeeze_me=False,
                chars_as_strings=True,
                mat_dtype=False,  # True would also cast complex data to real
                verify_compressed_data_integrity=True,
                spmatrix=False,
            )
    except NotImplementedError:
        raise PathError(f"{where}: {_MAT73_MESSAGE}", "file") from None
    except MemoryError:
        raise PathError(f"{where}: is too large to load", "file") from None
    except Exception as exc:  # scipy raises many types on malformed input; all mean the same
        raise PathError(f"{where}: is not a readable MAT-file ({_reason(exc)})", "file") from None
    return {key: value for key, value in contents.items() if not key.startswith("__")}


def _mark_logical(variables: dict[str, Any], logical: frozenset[str]) -> None:
    """Give MATLAB logical arrays a bool dtype; scipy returns their uint8 storage.

    ``logical`` holds ``NAME`` for top-level variables and ``NAME.FIELD`` for fields of
    top-level structs, as found by :class:`_Mat5Scanner`.
    """
    for label in logical:
        name, _, field = label.partition(".")
        value = variables.get(name)
        if not field:
            if isinstance(value, np.ndarray) and value.dtype.kind in "iu":
                variables[name] = value.astype(bool)
            continue
        if isinstance(value, np.ndarray) and value.dtype.kind == "O" and value.size == 1:
            item = value.reshape(-1)[0]
            member = getattr(item, field, None) if isinstance(item, mat_struct) else None
            if isinstance(member, np.ndarray) and member.dtype.kind in "iu":
                setattr(item, field, member.astype(bool))


def _choose_variable(variables: dict[str, Any], where: str) -> str:
    """Return the only path-like variable, or explain why there is not exactly one."""
    candidates = _path_variables(variables)
    if len(candidates) == 1:
        return candidates[0]
    if candidates:
        raise PathError(
            f"{where}: holds several paths ({', '.join(candidates)}): choose one with "
            f"FILE.mat:NAME, e.g. {where}:{candidates[0]}",
            "file",
        )
    listed = ", ".join(variables) if variables else "none"
    raise PathError(
        f"{where}: holds no path: expected a struct with fields x and y or an N x 2 / N x 3 "
        f"numeric matrix (variables: {listed})",
        "file",
    )


def _path_variables(variables: dict[str, Any]) -> list[str]:
    """Names of the variables that look like a path, in file order."""
    names = []
    for key, value in variables.items():
        fields = _struct_fields(value)
        if fields is not None:
            if "x" in fields and "y" in fields:
                names.append(key)
            continue
        matrix = _numeric_matrix(value)
        if matrix is not None and matrix.shape[0] >= 2:
            names.append(key)
    return names


def _available(variables: dict[str, Any]) -> str:
    """Describe what a caller may choose with FILE.mat:NAME."""
    candidates = _path_variables(variables)
    if candidates:
        return f"paths in the file: {', '.join(candidates)}"
    if variables:
        return f"it holds no path (variables: {', '.join(variables)})"
    return "it holds no variables"


def _mat_points(value: Any, where: str) -> NDArray[Any]:
    """Return the raw waypoint rows of a struct with fields x, y or of a numeric matrix."""
    fields = _struct_fields(value)
    if fields is not None:
        for axis in ("x", "y"):
            if axis not in fields:
                listed = ", ".join(fields) or "none"
                raise PathError(f"{where}: struct has no field {axis!r} (fields: {listed})", "file")
        x = _mat_vector(fields["x"], where, "x")
        y = _mat_vector(fields["y"], where, "y")
        if x.size != y.size:
            raise PathError(f"{where}: x has {x.size} values but y has {y.size}", "waypoints")
        return np.column_stack((x, y))
    matrix = _numeric_matrix(value)
    if matrix is None:
        raise PathError(
            f"{where}: is not a path: expected a struct with fields x and y or an N x 2 / "
            f"N x 3 numeric matrix, got {_describe(value)}",
            "file",
        )
    return matrix


def _struct_fields(value: Any) -> dict[str, Any] | None:
    """Return the fields of a single (1 x 1) MATLAB struct, or None if it is not one."""
    if isinstance(value, np.ndarray) and value.dtype.kind == "O" and value.size == 1:
        item = value.reshape(-1)[0]
        if isinstance(item, mat_struct):
            return {name: getattr(item, name) for name in item._fieldnames}
    return None


def _mat_vector(value: Any, where: str, axis: str) -> NDArray[Any]:
    """Return a struct field as a flat numeric vector (row or column in MATLAB)."""
    if not (isinstance(value, np.ndarray) and value.dtype.kind in "iuf"):
        raise PathError(
            f"{where}: field {axis} must be a numeric vector, got {_describe(value)}", "file"
        )
    if value.ndim > 2 or (value.ndim == 2 and min(value.shape) > 1):
        raise PathError(f"{where}: field {axis} must be a vector, got {_describe(value)}", "file")
    return value.reshape(-1)


def _numeric_matrix(value: Any) -> NDArray[Any] | None:
    """Return a real numeric matrix as rows of points (N x 2/3, or 2/3 x N transposed)."""
    if not (isinstance(value, np.ndarray) and value.dtype.kind in "iuf" and value.ndim == 2):
        return None
    if value.shape[1] in (2, 3):
        return value
    if value.shape[0] in (2, 3):
        return value.T
    return None


def _describe(value: Any) -> str:
    """Describe a loaded MATLAB value for a message, e.g. 'a 5x2 logical array'."""
    if isinstance(value, str):
        return "a variable scipy could not read"
    if scipy.sparse.issparse(value):
        return "a sparse matrix"
    if not isinstance(value, np.ndarray):
        return _type_name(value)
    shape = "x".join(str(n) for n in value.shape) or "scalar"
    kinds = {"b": "logical", "U": "char", "S": "char", "c": "complex", "O": "cell"}
    kind = kinds.get(value.dtype.kind, "numeric" if value.dtype.kind in "iuf" else "")
    if kind == "cell" and value.size and all(isinstance(v, mat_struct) for v in value.flat):
        kind = "struct"
    return f"a {shape} {kind} array".replace("  ", " ")


class _MatFormatError(Exception):
    """Internal: a MAT v5 file is malformed, or exceeds a structural limit."""


class _Mat5Scanner:
    """Walk a MAT v5 byte stream as scipy's reader will, refusing what scipy must not see.

    Checks: every numeric/char data element has a data type scipy knows (an unknown one
    makes scipy index outside a C array), nesting depth, the total number of nested
    cell/struct elements (scipy allocates them from the claimed dimensions), char arrays
    that claim characters without data (scipy allocates them), the decompressed size of
    compressed variables, and that every read stays inside its variable.  On the way it
    notes which variables (and fields of top-level structs) are MATLAB logical arrays.
    """

    def __init__(self, data: bytes, inflate_limit: int) -> None:
        """Prepare to scan ``data`` (a whole v5 file, 128-byte header included)."""
        self._data = data
        self._order = "<" if data[126:128] == b"IM" else ">"
        self._inflate_left = inflate_limit
        self._nested_left = _MAT_MAX_NESTED
        self._logical: set[str] = set()

    def scan(self) -> frozenset[str]:
        """Check every variable; return the labels of logical arrays (see _mark_logical).

        Raises _MatFormatError on the first problem.
        """
        data = self._data
        pos = 128
        while pos < len(data):
            mdtype, nbytes = self._pair(data, pos, len(data))
            start, end = pos + 8, pos + 8 + nbytes
            if nbytes == 0 or end > len(data):
                raise _MatFormatError("a variable is empty or truncated")
            if mdtype == _MI_COMPRESSED:
                self._compressed(memoryview(data)[start:end])
            elif mdtype == _MI_MATRIX:
                self._matrix(data, start, end, 0)
            else:
                raise _MatFormatError(f"unexpected data type {mdtype} at the top level")
            pos = end
        return frozenset(self._logical)

    def _compressed(self, chunk: memoryview) -> None:
        """Inflate one compressed variable (within the budget) and check the matrix in it."""
        inflater = zlib.decompressobj()
        try:
            inner = inflater.decompress(chunk, self._inflate_left + 1)
        except zlib.error as exc:
            raise _MatFormatError(f"corrupt compressed data: {exc}") from None
        if len(inner) > self._inflate_left:
            raise _MatFormatError("its compressed variables inflate beyond the size limit")
        self._inflate_left -= len(inner)
        mdtype, nbytes = self._pair(inner, 0, len(inner))
        if mdtype != _MI_MATRIX or nbytes == 0 or 8 + nbytes > len(inner):
            raise _MatFormatError("a compressed variable is not a complete array")
        self._matrix(inner, 8, 8 + nbytes, 0)

    def _matrix(self, buf: bytes, pos: int, end: int, depth: int, label: str | None = None) -> int:
        """Check one array's contents in buf[pos:end]; return where scipy stops reading.

        ``label`` names a struct field of a top-level variable (``NAME.FIELD``).
        """
        if depth > _MAT_MAX_DEPTH:
            raise _MatFormatError(f"arrays are nested more than {_MAT_MAX_DEPTH} levels deep")
        flags, _ = self._pair(buf, pos + 8, end)  # scipy skips the flags' own tag unread
        pos += 16
        mclass = flags & 0xFF
        is_complex = bool(flags >> 11 & 1)
        if mclass == _MX_OPAQUE:  # three int8 strings, then one nested array
            for _ in range(3):
                pos = self._element(buf, pos, end)[3]
            return self._child(buf, pos, end, depth)
        pos, count = self._dims(buf, pos, end)
        _, name_length, name_at, pos = self._element(buf, pos, end)
        if depth == 0:
            label = bytes(buf[name_at : name_at + name_length]).decode("latin1")
        if mclass in _MX_NUMERIC and flags >> 9 & 1 and label is not None:
            self._logical.add(label)
        if mclass in _MX_NUMERIC or mclass == _MX_SPARSE:
            parts = (2 if mclass == _MX_SPARSE else 0) + (2 if is_complex else 1)
            for _ in range(parts):
                pos = self._typed(buf, pos, end, _MI_NUMERIC)
            return pos
        if mclass == _MX_CHAR:
            mdtype, nbytes, _, after = self._element(buf, pos, end)
            if nbytes == 0 and count > _MAT_MAX_BLANK_CHARS:
                raise _MatFormatError(f"a char array claims {count} characters but holds none")
            if nbytes and mdtype not in _MI_CHAR:
                raise _MatFormatError(f"unsupported char data type {mdtype}")
            return after
        if mclass == _MX_CELL:
            self._reserve(count)
            for _ in range(count):
                pos = self._child(buf, pos, end, depth)
            return pos
        if mclass in (_MX_STRUCT, _MX_OBJECT):
            if mclass == _MX_OBJECT:
                pos = self._element(buf, pos, end)[3]  # the class name
            pos, fields = self._field_names(buf, pos, end)
            self._reserve(count * max(len(fields), 1))
            labelled = depth == 0 and count == 1 and label is not None
            for _ in range(count):
                for field in fields:
                    child = f"{label}.{field}" if labelled else None
                    pos = self._child(buf, pos, end, depth, child)
            return pos
        if mclass == _MX_FUNCTION:
            return self._child(buf, pos, end, depth)
        raise _MatFormatError(f"unknown array class {mclass}")

    def _child(self, buf: bytes, pos: int, end: int, depth: int, label: str | None = None) -> int:
        """Check a nested array (cell element, struct field); return the position after it."""
        mdtype, nbytes = self._pair(buf, pos, end)
        if mdtype != _MI_MATRIX:
            raise _MatFormatError(f"expected a nested array, found data type {mdtype}")
        if nbytes == 0:
            return pos + 8
        if pos + 8 + nbytes > end:
            raise _MatFormatError("a nested array runs past the end of its parent")
        return self._matrix(buf, pos + 8, pos + 8 + nbytes, depth + 1, label)

    def _dims(self, buf: bytes, pos: int, end: int) -> tuple[int, int]:
        """Read the dimensions element; return the next position and the element count."""
        mdtype, nbytes, start, after = self._element(buf, pos, end)
        if mdtype not in (_MI_INT32, _MI_UINT32) or not 8 <= nbytes <= 128:
            # MATLAB always writes at least 2 dimensions; scipy's char conversion reads
            # outside its array when there are none.
            raise _MatFormatError("malformed array dimensions")
        dims = struct.unpack_from(f"{self._order}{nbytes // 4}i", buf, start)
        if any(d < 0 for d in dims):
            raise _MatFormatError("negative array dimension")
        return after, math.prod(dims)

    def _field_names(self, buf: bytes, pos: int, end: int) -> tuple[int, list[str]]:
        """Read a struct's field-name length and names; return next position and names."""
        mdtype, nbytes, start, pos = self._element(buf, pos, end)
        if mdtype not in (_MI_INT32, _MI_UINT32) or nbytes != 4:
            raise _MatFormatError("malformed struct field names")
        (name_length,) = struct.unpack_from(f"{self._order}i", buf, start)
        if name_length <= 0:
            raise _MatFormatError("malformed struct field names")
        _, names_bytes, names_at, pos = self._element(buf, pos, end)
        if names_bytes // name_length > self._nested_left:
            raise _MatFormatError(f"it holds more than {_MAT_MAX_NESTED} nested arrays")
        names = [
            bytes(buf[at : at + name_length]).split(b"\0", 1)[0].decode("utf-8", "replace")
            for at in range(names_at, names_at + names_bytes - name_length + 1, name_length)
        ]
        return pos, names

    def _typed(self, buf: bytes, pos: int, end: int, allowed: frozenset[int]) -> int:
        """Check a numeric data element's type; return the position after it."""
        mdtype, _, _, after = self._element(buf, pos, end)
        if mdtype not in allowed:
            raise _MatFormatError(f"unsupported numeric data type {mdtype}")
        return after

    def _element(self, buf: bytes, pos: int, end: int) -> tuple[int, int, int, int]:
        """Read a data element's tag: (type, byte count, data offset, next position)."""
        word, second = self._pair(buf, pos, end)
        if word >> 16:  # small data element: count and type share the first word
            nbytes = word >> 16
            if nbytes > 4:
                raise _MatFormatError("malformed small data element")
            return word & 0xFFFF, nbytes, pos + 4, pos + 8
        if pos + 8 + second > end:
            raise _MatFormatError("a data element runs past the end of its array")
        return word, second, pos + 8, pos + 8 + second + (-second % 8)

    def _pair(self, buf: bytes, pos: int, end: int) -> tuple[int, int]:
        """Read two uint32 at pos, which must lie inside buf[:end]."""
        if pos + 8 > min(end, len(buf)):
            raise _MatFormatError("truncated data")
        first, second = struct.unpack_from(f"{self._order}II", buf, pos)
        return int(first), int(second)

    def _reserve(self, count: int) -> None:
        """Count nested elements against the per-file budget."""
        if count > self._nested_left:
            raise _MatFormatError(f"it holds more than {_MAT_MAX_NESTED} nested arrays")
        self._nested_left -= count


# --------------------------------------------------------------------------- helpers


def _display(path: str) -> str:
    """Show a file name in a message: as given, or quoted if it holds odd characters."""
    return path if path.isprintable() else repr(path)


def _preview(value: Any) -> str:
    """repr() of a value, shortened for a message."""
    text = repr(value)
    if len(text) > _PREVIEW_CHARS:
        return text[: _PREVIEW_CHARS - 3] + "..."
    return text


def _reason(exc: BaseException) -> str:
    """One short line describing an exception from a parser."""
    lines = str(exc).splitlines()
    text = lines[0] if lines else ""
    text = text if len(text) <= 100 else text[:97] + "..."
    return f"{type(exc).__name__}: {text}" if text else type(exc).__name__


def _type_name(value: Any) -> str:
    """'a dict', 'an int', ... for messages."""
    name = type(value).__name__
    return f"an {name}" if name[:1].lower() in "aeiou" else f"a {name}"
