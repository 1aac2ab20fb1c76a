"""What every bench script writes with ``--json PATH``: one flat JSON object of figures.

Keys carry their unit as a suffix (``_s``, ``_ms``, ``_percent``, ``_cores``, ``_count``;
``_ratio`` for dimensionless ones such as real-time factors), values are finite numbers,
so ``bench.suite`` can read any script's figures the same way. A figure that could not be
measured (NaN: no samples) is left out rather than written.

Reading is lenient about key names (another script may name its keys its own way): any
finite number is a figure; other values are skipped.
"""

from __future__ import annotations

import json
import math
import re
from collections.abc import Mapping
from pathlib import Path
from typing import Final

UNIT_SUFFIXES: Final = ("_s", "_ms", "_percent", "_cores", "_count", "_ratio", "_hz")
"""The unit a key ends with."""

_KEY: Final = re.compile(r"[a-z0-9]+(_[a-z0-9]+)*")


def check_figures(figures: Mapping[str, object]) -> dict[str, float]:
    """The figures as a plain dict; ValueError for a bad key or a non-finite value."""
    out: dict[str, float] = {}
    for key, value in figures.items():
        if not _KEY.fullmatch(key) or not key.endswith(UNIT_SUFFIXES):
            raise ValueError(f"figure key {key!r}: lower_snake_case ending in a unit suffix")
        if isinstance(value, bool) or not isinstance(value, int | float):
            raise ValueError(f"figure {key}: expected a number, got {value!r}")
        if not math.isfinite(value):
            raise ValueError(f"figure {key}: not finite ({value})")
        out[key] = float(value)
    return out


def write_json(path: Path, figures: Mapping[str, object]) -> None:
    """Write the checked figures to ``path`` (parents created)."""
    measured = {
        k: v for k, v in figures.items() if not (isinstance(v, float) and not math.isfinite(v))
    }
    checked = check_figures(measured)
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(checked, indent=2, sort_keys=True) + "\n", encoding="utf-8")


def read_json(path: Path) -> dict[str, float]:
    """The numeric figures a script wrote; ValueError when the file is not a JSON object."""
    doc = json.loads(path.read_text(encoding="utf-8"))
    if not isinstance(doc, dict):
        raise ValueError(f"{path}: expected a JSON object")
    return {
        str(k): float(v)
        for k, v in doc.items()
        if isinstance(v, int | float) and not isinstance(v, bool) and math.isfinite(v)
    }
