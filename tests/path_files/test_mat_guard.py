"""Tests for server.path_files.mat5_guard: crafted MAT v5 files must give a PathError."""

from __future__ import annotations

import io
import struct
import subprocess
import sys
from pathlib import Path
from typing import Any

import numpy as np
import scipy.io

from tests.path_files.helpers import SQUARE, raises_path_error, savemat, write

_MUTATION_SCRIPT = """
import io, random, struct, zlib
import numpy as np, scipy.io
from server.path_files import PathError, load_path_file
cell = np.empty((1, 3), dtype=object)
cell[0, 0], cell[0, 1], cell[0, 2] = "txt", np.eye(2), {{"q": 1.0}}
rp = {{"x": np.c_[[0.0, 1, 2]], "y": np.c_[[0.0, 1, 0]], "t0": {{"yaw": 0.05}}, "name": "rp"}}
variables = {{"rp": rp, "c": cell, "flag": np.array([[True, False]]), "s": "hello",
             "cx": np.array([[1 + 2j, 3]]), "i8": np.array([[1, 2]], np.int8)}}
buffer = io.BytesIO()
scipy.io.savemat(buffer, variables)
base = buffer.getvalue()
awkward = [0, 1, 2, 4, 5, 6, 8, 9, 14, 15, 16, 17, 18, 19, 99, 0xFFFF, 0x10000, 0x40001,
           0x7FFFFFFF, 0x80000000, 0xFFFFFFFF, 50000]
rng = random.Random(1234)
survived = 0
for round_ in range({rounds}):
    data = bytearray(base)
    for _ in range(rng.randint(1, 3)):
        at = 128 + 4 * rng.randrange((len(data) - 128) // 4)
        struct.pack_into("<I", data, at, rng.choice(awkward))
    if round_ % 2:  # the same damage inside a compressed variable
        packed = zlib.compress(bytes(data[128:]))
        data = data[:128] + struct.pack("<II", 15, len(packed)) + packed
    path = "{folder}/m.mat"
    with open(path, "wb") as fh:
        fh.write(data)
    try:
        load_path_file(path + ":rp")
    except PathError:
        pass
    survived += 1
print(survived)
"""


def _mat_bytes(variables: dict[str, Any], **kwargs: Any) -> bytearray:
    """An uncompressed little-endian v5 MAT-file in memory, for patching."""
    buffer = io.BytesIO()
    scipy.io.savemat(buffer, variables, **kwargs)
    return bytearray(buffer.getvalue())


class TestHostileMat:
    """Files crafted to crash, hang or exhaust scipy's reader must give a PathError."""

    def test_unknown_data_type_code(self, tmp_path: Path) -> None:
        # Unchecked, this makes scipy's reader index outside a C array (a segfault).
        data = _mat_bytes({"a": np.array(SQUARE)})
        at = data.index(struct.pack("<II", 9, 64), 128)  # the miDOUBLE data element
        struct.pack_into("<I", data, at, 99)
        raises_path_error(
            write(tmp_path / "p.mat", bytes(data)), "unsupported numeric data type 99"
        )

    def test_huge_dimensions_claimed_for_a_cell(self, tmp_path: Path) -> None:
        cell = np.empty((1, 2), dtype=object)
        cell[0, 0], cell[0, 1] = 1.0, 2.0
        data = _mat_bytes({"c": cell})
        at = data.index(struct.pack("<IIii", 5, 8, 1, 2), 128)  # the dimensions element
        struct.pack_into("<ii", data, at + 8, 50_000, 50_000)
        raises_path_error(write(tmp_path / "p.mat", bytes(data)), "nested arrays")

    def test_huge_dimensions_claimed_for_an_empty_char_array(self, tmp_path: Path) -> None:
        data = _mat_bytes({"s": np.array(["ab"])})
        at = data.index(struct.pack("<IIii", 5, 8, 1, 2), 128)
        struct.pack_into("<ii", data, at + 8, 60_000, 60_000)
        chars = data.index(struct.pack("<HH", 16, 2), at)  # small element holding 'ab'
        struct.pack_into("<II", data, chars, 16, 0)
        raises_path_error(write(tmp_path / "p.mat", bytes(data)), "claims 3600000000 characters")

    def test_huge_dimensions_claimed_for_a_numeric_array(self, tmp_path: Path) -> None:
        data = _mat_bytes({"a": np.array(SQUARE)})
        at = data.index(struct.pack("<IIii", 5, 8, 4, 2), 128)
        struct.pack_into("<ii", data, at + 8, 2**31 - 1, 2**31 - 1)
        raises_path_error(write(tmp_path / "p.mat", bytes(data)), "not a readable MAT-file")

    def test_char_array_without_dimensions(self, tmp_path: Path) -> None:
        # Unchecked, scipy's char conversion reads outside its array (a segfault).
        data = _mat_bytes({"s": "hello"})
        at = data.index(struct.pack("<IIii", 5, 8, 1, 5), 128)
        struct.pack_into("<I", data, at + 4, 0)
        raises_path_error(write(tmp_path / "p.mat", bytes(data)), "malformed array dimensions")

    def test_deep_nesting(self, tmp_path: Path) -> None:
        value: Any = np.array(SQUARE)
        for _ in range(100):
            cell = np.empty((1, 1), dtype=object)
            cell[0, 0] = value
            value = cell
        path = write(tmp_path / "p.mat", bytes(_mat_bytes({"deep": value})))
        raises_path_error(path, "nested more than 64 levels deep")

    def test_decompression_bomb(self, tmp_path: Path) -> None:
        path = savemat(
            tmp_path / "p.mat", {"z": np.zeros((4_000_000, 1), np.uint8)}, do_compression=True
        )
        assert path.stat().st_size < 100_000
        raises_path_error(path, "inflate beyond the size limit", max_bytes=100_000)

    def test_mutated_files_never_crash(self, tmp_path: Path) -> None:
        # Overwrite aligned words (tags, sizes, dimensions, flags) of a rich file with
        # awkward values; each result must load or raise PathError.  Run in a subprocess
        # so that a regression shows as a failure rather than killing the test run.
        code = _MUTATION_SCRIPT.format(folder=str(tmp_path), rounds=400)
        done = subprocess.run(
            [sys.executable, "-c", code], capture_output=True, text=True, timeout=300
        )
        assert done.returncode == 0, done.stderr[-2000:]
        assert done.stdout.strip() == "400"

    def test_bad_compressed_stream(self, tmp_path: Path) -> None:
        header = b"MATLAB 5.0 MAT-file".ljust(116, b" ") + bytes(8) + b"\x00\x01IM"
        data = header + struct.pack("<II", 15, 16) + b"not zlib at all!"
        raises_path_error(write(tmp_path / "p.mat", data), "corrupt compressed data")
