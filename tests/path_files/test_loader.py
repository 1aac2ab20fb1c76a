"""Tests for server.path_files.loader: finding, checking and reading files; dump_path_csv."""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np
import pytest

from server.path_files import SUPPORTED_SUFFIXES, PathError, dump_path_csv, load_path_file
from tests.path_files.helpers import REPO, SQUARE, raises_path_error, write

_NOBODY = 65534
"""The unprivileged uid/gid test_unreadable drops to when the tests run as root."""

_UNREADABLE_SCRIPT = """
import os, sys
from server.path_files import PathError, load_path_file
path, nobody = sys.argv[1], int(sys.argv[2])
os.setgroups([])
os.setgid(nobody)
os.setuid(nobody)
assert (os.getuid(), os.geteuid(), os.getgid(), os.getegid()) == (nobody,) * 4
try:
    load_path_file(path)
except PathError as err:
    assert str(err) == err.message
    print(err)
else:
    sys.exit("loaded a file that should be unreadable")
"""


class TestFiles:
    def test_missing_file(self, tmp_path: Path) -> None:
        err = raises_path_error(tmp_path / "absent.csv", "no such file")
        assert (err.field, err.index) == ("file", None)

    def test_directory(self, tmp_path: Path) -> None:
        (tmp_path / "dir.csv").mkdir()
        raises_path_error(tmp_path / "dir.csv", "is a directory")

    @pytest.mark.parametrize("name", ["p.xlsx", "p", "p.csv.bak", "p.json:rover"])
    def test_unsupported_suffix_names_supported_ones(self, tmp_path: Path, name: str) -> None:
        err = raises_path_error(
            write(tmp_path / "x.csv", "0,0\n1,1\n").with_name(name), "unsupported file type"
        )
        for suffix in SUPPORTED_SUFFIXES:
            assert suffix in str(err)

    def test_empty_file(self, tmp_path: Path) -> None:
        for name in ("e.csv", "e.json", "e.mat"):
            raises_path_error(write(tmp_path / name, b""), "is empty")

    def test_too_large_is_checked_before_reading(self, tmp_path: Path) -> None:
        path = tmp_path / "big.csv"
        with path.open("wb") as fh:  # a sparse file: large, but nothing written
            fh.truncate(17 * 2**20)
        raises_path_error(path, f"is {17 * 2**20} bytes; the limit is {16 * 2**20} bytes")
        small = write(tmp_path / "small.csv", "0,0\n1,1\n")
        raises_path_error(small, "is 8 bytes; the limit is 4 bytes", max_bytes=4)

    @pytest.mark.skipif(not hasattr(os, "mkfifo"), reason="needs FIFOs")
    def test_fifo_is_refused_without_blocking(self, tmp_path: Path) -> None:
        fifo = tmp_path / "pipe.csv"
        os.mkfifo(fifo)
        raises_path_error(fifo, "not a regular file")

    @pytest.mark.skipif(os.name == "nt", reason="needs POSIX permissions")
    def test_unreadable(self, tmp_path: Path) -> None:
        if os.geteuid() != 0:
            path = write(tmp_path / "p.csv", "0,0\n1,1\n")
            path.chmod(0)
            try:
                raises_path_error(path, "permission denied")
            finally:
                path.chmod(0o600)
            return
        # Root reads any file, so load in a child that drops to an unprivileged uid.  It
        # drops after its imports: the interpreter may live where that uid cannot go.
        folder = Path(tempfile.mkdtemp())
        try:
            folder.chmod(0o755)  # the child must be able to reach the file
            path = write(folder / "p.csv", "0,0\n1,1\n")
            path.chmod(0)
            done = subprocess.run(
                [sys.executable, "-c", _UNREADABLE_SCRIPT, str(path), str(_NOBODY)],
                capture_output=True,
                text=True,
                timeout=120,
                cwd=REPO,
            )
        finally:
            shutil.rmtree(folder)
        assert done.returncode == 0, done.stdout + done.stderr[-2000:]
        message = done.stdout.rstrip("\n")
        assert message
        assert "\n" not in message
        assert message == f"{path}: cannot be read (permission denied)"

    def test_odd_file_names_stay_on_one_line(self, tmp_path: Path) -> None:
        with pytest.raises(PathError, match="no such file") as info:
            load_path_file(str(tmp_path / "two\nlines.csv"))
        assert "\n" not in str(info.value)
        assert "two\\nlines.csv" in str(info.value)
        with pytest.raises(PathError, match="not a valid file name"):
            load_path_file("nul\x00byte.csv")

    def test_max_bytes_must_be_positive(self, tmp_path: Path) -> None:
        with pytest.raises(ValueError, match="max_bytes"):
            load_path_file(tmp_path / "p.csv", max_bytes=0)


class TestDumpPathCsv:
    def test_round_trip_is_exact(self, tmp_path: Path) -> None:
        points = np.array([[57.93, 36.4895], [0.1 + 0.2, -1e-7], [1e16, 2.5e-300]])
        path = tmp_path / "out.csv"
        dump_path_csv(points, path)
        assert path.read_text(encoding="utf-8").splitlines()[0] == "x_m,y_m"
        loaded = load_path_file(path)
        assert loaded.tobytes() == points.tobytes()

    def test_round_trip_of_repo_path(self, tmp_path: Path) -> None:
        original = load_path_file(REPO / "scenarios" / "paths" / "path2.csv")
        dump_path_csv(original, str(tmp_path / "p2.csv"))
        np.testing.assert_array_equal(load_path_file(tmp_path / "p2.csv"), original)

    def test_drops_z(self, tmp_path: Path) -> None:
        dump_path_csv([[0, 0, 9], [1, 2, 9]], tmp_path / "p.csv")
        assert (tmp_path / "p.csv").read_text(encoding="utf-8") == "x_m,y_m\n0.0,0.0\n1.0,2.0\n"

    def test_invalid_points_are_refused(self, tmp_path: Path) -> None:
        with pytest.raises(PathError, match="waypoint 1 repeats"):
            dump_path_csv([[0, 0], [0, 0]], tmp_path / "p.csv")
        assert not (tmp_path / "p.csv").exists()

    def test_unwritable_destination(self, tmp_path: Path) -> None:
        with pytest.raises(PathError, match="cannot be written") as info:
            dump_path_csv(SQUARE, tmp_path / "missing" / "p.csv")
        assert info.value.field == "file"
