"""MATLAB ``.mat`` path files, read with ``scipy.io.loadmat``.

A path is a struct with fields x and y or an N x 2 / N x 3 numeric matrix; ``FILE.mat:NAME``
chooses the variable. A file without either that holds numeric vectors ``x`` and ``y``
(MATLAB's ``save f.mat x y``) is the path of those two.  Every MAT v5 file is checked by
:class:`~server.path_files.mat5_guard.Mat5Scanner` before scipy reads it.  MATLAB logical
arrays count as booleans, not numbers.
"""

from __future__ import annotations

import io
import os
import warnings
from typing import Any, Final

import numpy as np
import scipy.io
import scipy.sparse
from numpy.typing import NDArray
from scipy.io.matlab import mat_struct

from server.path_files.errors import PathError
from server.path_files.mat5_guard import MAT_INFLATE_FACTOR, Mat5Scanner, MatFormatError
from server.path_files.messages import display, reason, type_name
from server.path_files.waypoints import validated

_HDF5_SIGNATURE: Final = b"\x89HDF\r\n\x1a\n"
_MAT73_MESSAGE: Final = "MATLAB v7.3 (HDF5) files are not supported; save with -v7"


def split_spec(spec: str | os.PathLike[str]) -> tuple[str, str | None]:
    """Split ``FILE.mat:NAME`` into (file, name); anything else is (file, None).

    Only the last ':' splits, and only when what precedes it ends in ``.mat``, so Windows
    drive letters and directories with colons are left alone.
    """
    try:
        text = os.fspath(spec)
    except TypeError:
        raise PathError(
            f"a path file must be named by a string, got {type_name(spec)}", "file"
        ) from None
    if not isinstance(text, str):
        raise PathError("a path file must be named by a string, not bytes", "file")
    head, colon, name = text.rpartition(":")
    if not colon or not head.lower().endswith(".mat"):
        return text, None
    if not name.strip():
        raise PathError(f"{display(head)}: no variable name after ':'", "file")
    return head, name.strip()


def load_mat(data: bytes, where: str, name: str | None, max_bytes: int) -> NDArray[np.float64]:
    """Load a MAT-file's path: the variable ``name``, or its only path-like variable."""
    version = _mat_version(data)
    if version == 73:
        raise PathError(f"{where}: {_MAT73_MESSAGE}", "file")
    if version == 0:
        raise PathError(f"{where}: is not a MATLAB MAT-file (unrecognised header)", "file")
    logical: frozenset[str] = frozenset()
    if version == 5:
        try:
            logical = Mat5Scanner(data, MAT_INFLATE_FACTOR * max_bytes).scan()
        except MatFormatError as exc:
            raise PathError(f"{where}: is not a readable MAT-file ({exc})", "file") from None
    variables = _loadmat(data, where)
    _mark_logical(variables, logical)
    if name is None and not _path_variables(variables) and _has_xy_vectors(variables):
        return validated(_xy_columns(variables["x"], variables["y"], where), where)
    if name is None:
        name = _choose_variable(variables, where)
    elif name not in variables:
        raise PathError(f"{where}: has no variable {name!r}; {_available(variables)}", "file")
    return validated(_mat_points(variables[name], f"{where}:{name}"), f"{where}:{name}")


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
        raise PathError(f"{where}: is not a readable MAT-file ({reason(exc)})", "file") from None
    return {key: value for key, value in contents.items() if not key.startswith("__")}


def _mark_logical(variables: dict[str, Any], logical: frozenset[str]) -> None:
    """Give MATLAB logical arrays a bool dtype; scipy returns their uint8 storage.

    ``logical`` holds ``NAME`` for top-level variables and ``NAME.FIELD`` for fields of
    top-level structs, as found by :class:`Mat5Scanner`.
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
            f"{where}: holds several paths ({', '.join(candidates)}): name the one to use"
            f" ({where}:{candidates[0]} on the command line, struct={candidates[0]} in an"
            " upload)",
            "file",
        )
    listed = ", ".join(variables) if variables else "none"
    raise PathError(
        f"{where}: holds no path: expected a struct with fields x and y, an N x 2 / N x 3 "
        f"numeric matrix, or numeric vectors x and y (variables: {listed})",
        "file",
    )


def _has_xy_vectors(variables: dict[str, Any]) -> bool:
    """The file holds variables ``x`` and ``y`` that are numeric vectors (MATLAB's
    ``save f.mat x y``)."""
    return all(_is_numeric_vector(variables.get(axis)) for axis in ("x", "y"))


def _is_numeric_vector(value: Any) -> bool:
    return (
        isinstance(value, np.ndarray)
        and value.dtype.kind in "iuf"
        and value.size > 0
        and (value.ndim == 1 or (value.ndim == 2 and min(value.shape) == 1))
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
        return _xy_columns(fields["x"], fields["y"], where)
    matrix = _numeric_matrix(value)
    if matrix is None:
        raise PathError(
            f"{where}: is not a path: expected a struct with fields x and y or an N x 2 / "
            f"N x 3 numeric matrix, got {_describe(value)}",
            "file",
        )
    return matrix


def _xy_columns(x_value: Any, y_value: Any, where: str) -> NDArray[Any]:
    """The waypoint rows of two vectors x and y (a struct's fields or two variables)."""
    x = _mat_vector(x_value, where, "x")
    y = _mat_vector(y_value, where, "y")
    if x.size != y.size:
        raise PathError(f"{where}: x has {x.size} values but y has {y.size}", "waypoints")
    return np.column_stack((x, y))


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
        return type_name(value)
    shape = "x".join(str(n) for n in value.shape) or "scalar"
    kinds = {"b": "logical", "U": "char", "S": "char", "c": "complex", "O": "cell"}
    kind = kinds.get(value.dtype.kind, "numeric" if value.dtype.kind in "iuf" else "")
    if kind == "cell" and value.size and all(isinstance(v, mat_struct) for v in value.flat):
        kind = "struct"
    return f"a {shape} {kind} array".replace("  ", " ")
