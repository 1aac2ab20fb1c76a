"""Shared helpers for the server.path_files tests: files, MATLAB values, error checks."""

from __future__ import annotations

import os
from pathlib import Path
from typing import Any

import numpy as np
import pytest
import scipy.io

from server.path_files import PathError, load_path_file

REPO = Path(__file__).resolve().parents[2]
SQUARE = [[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]]


def col(values: Any) -> np.ndarray:
    """A MATLAB column vector."""
    return np.asarray(values, dtype=np.float64).reshape(-1, 1)


def rover_struct(name: str, x: Any, y: Any) -> dict[str, Any]:
    """A struct laid out like the seed's target_path.mat entries."""
    return {
        "x": col(x),
        "y": col(y),
        "z": col(np.zeros(len(x))),
        "t0": {"yaw": 0.05},
        "name": name,
        "Offset_vis_z": 0.1,
    }


def write(path: Path, content: str | bytes) -> Path:
    """Write text (UTF-8) or bytes to path and return it."""
    if isinstance(content, bytes):
        path.write_bytes(content)
    else:
        path.write_text(content, encoding="utf-8")
    return path


def savemat(path: Path, variables: dict[str, Any], **kwargs: Any) -> Path:
    """savemat into path and return it."""
    scipy.io.savemat(path, variables, **kwargs)
    return path


def raises_path_error(spec: str | os.PathLike[str], match: str, **kwargs: Any) -> PathError:
    """load_path_file must raise a one-line PathError naming the file and matching ``match``."""
    with pytest.raises(PathError, match=match) as info:
        load_path_file(spec, **kwargs)
    err = info.value
    assert "\n" not in str(err)
    assert str(err) == err.message
    assert os.path.basename(os.fspath(spec)).split(":")[0] in str(err)
    return err
