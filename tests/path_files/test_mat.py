"""Tests for server.path_files.mat_format: MATLAB .mat path files read with loadmat."""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np
import pytest
import scipy.sparse

from server.path_files import load_path_file
from tests.path_files.helpers import SQUARE, col, raises_path_error, rover_struct, savemat, write


class TestMat:
    def test_seed_layout_needs_a_name(self, seed_mat: Path) -> None:
        err = raises_path_error(
            seed_mat,
            r"holds several paths \(rover_path1, rover_path2\): name the one to use"
            r" \(.*:rover_path1 on the command line, struct=rover_path1 in an upload\)",
        )
        assert err.field == "file"

    def test_seed_layout_pick_by_name(self, seed_mat: Path) -> None:
        first = load_path_file(f"{seed_mat}:rover_path1")
        np.testing.assert_array_equal(first, [[0, 0], [1, 1], [2, 0], [3, 1]])
        second = load_path_file(f"{seed_mat}:rover_path2")
        np.testing.assert_array_equal(second, [[10, 5], [11, 6], [12, 7]])

    def test_unknown_name_lists_available(self, seed_mat: Path) -> None:
        err = raises_path_error(
            f"{seed_mat}:rover_path3", r"no variable 'rover_path3'.*rover_path1, rover_path2"
        )
        assert err.field == "file"

    def test_empty_name(self, seed_mat: Path) -> None:
        raises_path_error(f"{seed_mat}:", "no variable name after ':'")

    def test_single_struct_with_row_vectors_compressed(self, tmp_path: Path) -> None:
        path = savemat(
            tmp_path / "one.MAT",
            {"only": {"x": np.array([[0.0, 1.0, 1.0, 0.0]]), "y": np.array([[0.0, 0, 1, 1]])}},
            do_compression=True,
        )
        np.testing.assert_array_equal(load_path_file(path), SQUARE)

    def test_single_seed_struct_among_other_variables(self, tmp_path: Path) -> None:
        path = savemat(
            tmp_path / "p.mat",
            {
                "rover_path1": rover_struct("rover_path1", [0, 1, 1, 0], [0, 0, 1, 1]),
                "speed": 0.3,
                "note": "test drive",
                "origin": np.array([[1.0, 2.0]]),
            },
        )
        np.testing.assert_array_equal(load_path_file(path), SQUARE)

    @pytest.mark.parametrize(
        "matrix",
        [np.array(SQUARE), np.array(SQUARE).T, np.column_stack([SQUARE, np.ones(4)])],
    )
    def test_plain_matrix_variable(self, tmp_path: Path, matrix: np.ndarray) -> None:
        path = savemat(tmp_path / "m.mat", {"wp": matrix})
        np.testing.assert_array_equal(load_path_file(path), SQUARE)
        np.testing.assert_array_equal(load_path_file(f"{path}:wp"), SQUARE)

    def test_integer_matrix_and_v4_file(self, tmp_path: Path) -> None:
        ints = savemat(tmp_path / "i.mat", {"wp": np.array(SQUARE, dtype=np.int16)})
        np.testing.assert_array_equal(load_path_file(ints), SQUARE)
        v4 = savemat(tmp_path / "v4.mat", {"wp": np.array(SQUARE)}, format="4")
        np.testing.assert_array_equal(load_path_file(v4), SQUARE)

    def test_path_object_spec_with_name(self, seed_mat: Path) -> None:
        spec = Path(f"{seed_mat}:rover_path2")
        assert load_path_file(spec).shape == (3, 2)

    @pytest.mark.skipif(os.name == "nt", reason="colons are not allowed in Windows file names")
    def test_colons_in_directory_names(self, tmp_path: Path) -> None:
        folder = tmp_path / "run:3"
        folder.mkdir()
        path = savemat(
            folder / "p.mat",
            {"a": rover_struct("a", [0, 1], [0, 0]), "b": rover_struct("b", [5, 6], [0, 0])},
        )
        np.testing.assert_array_equal(load_path_file(f"{path}:b"), [[5, 0], [6, 0]])
        csv = write(folder / "p.csv", "0,0\n1,1\n")
        assert load_path_file(str(csv)).shape == (2, 2)

    def test_validation_errors_name_the_variable(self, tmp_path: Path) -> None:
        path = savemat(tmp_path / "p.mat", {"rp": rover_struct("rp", [0, 1, 1], [0, 2, 2])})
        err = raises_path_error(path, r"p\.mat:rp: waypoint 2 repeats waypoint 1")
        assert (err.field, err.index) == ("waypoints", 2)
        nan = savemat(tmp_path / "n.mat", {"rp": rover_struct("rp", [0, np.nan], [0, 1])})
        assert raises_path_error(nan, "waypoint 1: x is nan").index == 1

    def test_one_point_struct(self, tmp_path: Path) -> None:
        raises_path_error(
            savemat(tmp_path / "p.mat", {"rp": {"x": 1.0, "y": 2.0}}), "at least 2 waypoints"
        )

    def test_no_path_in_file(self, tmp_path: Path) -> None:
        path = savemat(tmp_path / "p.mat", {"speed": 0.3, "note": "hello"})
        raises_path_error(path, r"holds no path.*\(variables: speed, note\)")
        raises_path_error(f"{path}:note", "is not a path: .* got a 1 char array")

    def test_struct_without_y(self, tmp_path: Path) -> None:
        path = savemat(tmp_path / "p.mat", {"rp": {"x": col([0, 1]), "h": col([0, 1])}})
        raises_path_error(path, "holds no path")
        raises_path_error(f"{path}:rp", r"struct has no field 'y' \(fields: x, h\)")

    def test_mismatched_field_lengths(self, tmp_path: Path) -> None:
        path = savemat(tmp_path / "p.mat", {"rp": {"x": col([0, 1, 2]), "y": col([0, 1])}})
        raises_path_error(path, "x has 3 values but y has 2")

    def test_strings_where_numbers_should_be(self, tmp_path: Path) -> None:
        strings = np.array(["0", "1", "2"], dtype=object).reshape(-1, 1)
        path = savemat(tmp_path / "p.mat", {"rp": {"x": strings, "y": col([0, 1, 2])}})
        raises_path_error(f"{path}:rp", "field x must be a numeric vector, got a 3x1 cell array")
        text = savemat(tmp_path / "t.mat", {"rp": {"x": "abc", "y": "def"}})
        raises_path_error(text, "field x must be a numeric vector, got a 1 char array")

    @pytest.mark.parametrize("compress", [False, True])
    def test_logical_field_is_not_numeric(self, tmp_path: Path, compress: bool) -> None:
        flags = np.array([[True], [False], [True]])
        path = savemat(
            tmp_path / "p.mat",
            {"rp": {"x": flags, "y": col([0, 1, 2])}, "m": flags.repeat(2, axis=1)},
            do_compression=compress,
        )
        raises_path_error(
            path, "p.mat:rp: field x must be a numeric vector, got a 3x1 logical array"
        )
        raises_path_error(f"{path}:m", "got a 3x2 logical array")

    def test_matrix_field_is_not_a_vector(self, tmp_path: Path) -> None:
        path = savemat(tmp_path / "p.mat", {"rp": {"x": np.ones((3, 3)), "y": col([0, 1, 2])}})
        raises_path_error(path, "field x must be a vector, got a 3x3 numeric array")

    def test_nested_cells(self, tmp_path: Path) -> None:
        inner = np.empty((1, 2), dtype=object)
        inner[0, 0], inner[0, 1] = np.array(SQUARE), "label"
        outer = np.empty((1, 1), dtype=object)
        outer[0, 0] = inner
        path = savemat(tmp_path / "p.mat", {"c": outer})
        raises_path_error(path, "holds no path")
        raises_path_error(f"{path}:c", "is not a path: .* got a 1x1 cell array")

    def test_struct_array_logical_sparse_and_complex_are_not_paths(self, tmp_path: Path) -> None:
        structs = np.empty((1, 2), dtype=[("x", object), ("y", object)])  # a struct array
        structs[0, 0] = (col([0, 1]), col([0, 1]))
        structs[0, 1] = (col([2, 3]), col([2, 3]))
        path = savemat(
            tmp_path / "p.mat",
            {
                "arr": structs,
                "flags": np.array([[True, False], [False, True]]),
                "sp": scipy.sparse.csc_array(np.array(SQUARE)),
                "cx": np.array(SQUARE) * (1 + 1j),
            },
        )
        raises_path_error(path, "holds no path")
        raises_path_error(f"{path}:arr", "got a 1x2 struct array")
        raises_path_error(f"{path}:flags", "got a 2x2 logical array")
        raises_path_error(f"{path}:sp", "got a sparse matrix")
        raises_path_error(f"{path}:cx", "got a 4x2 complex array")

    @pytest.mark.parametrize("variant", ["matlab", "spaces", "bare"])
    def test_v73_hdf5(self, tmp_path: Path, variant: str) -> None:
        text = b"MATLAB 7.3 MAT-file, Platform: GLNXA64, Created on: Mon Jan 1 00:00:00 2024 HDF5"
        if variant == "matlab":
            header = text.ljust(116, b" ") + bytes(8) + b"\x00\x02IM"
            data = header.ljust(512, b"\x00")
        elif variant == "spaces":
            data = text.ljust(512, b" ")
        else:
            data = b""
        data += b"\x89HDF\r\n\x1a\n" + bytes(range(256)) * 4
        err = raises_path_error(
            write(tmp_path / "v73.mat", data),
            r"MATLAB v7\.3 \(HDF5\) files are not supported; save with -v7",
        )
        assert err.field == "file"

    @pytest.mark.parametrize("seed", range(8))
    def test_garbage_bytes(self, tmp_path: Path, seed: int) -> None:
        data = np.random.default_rng(seed).integers(0, 256, 2048, dtype=np.uint8).tobytes()
        if seed % 2:  # a plausible v5 header followed by garbage
            data = b"MATLAB 5.0 MAT-file".ljust(124, b" ") + b"\x00\x01IM" + data
        raises_path_error(write(tmp_path / "g.mat", data), "MAT-file")

    def test_tiny_and_truncated_files(self, tmp_path: Path, seed_mat: Path) -> None:
        raises_path_error(write(tmp_path / "t.mat", b"MATLAB"), "not a MATLAB MAT-file")
        data = seed_mat.read_bytes()
        for cut in (130, len(data) // 2, len(data) - 3):
            raises_path_error(write(tmp_path / "cut.mat", data[:cut]), "not a readable MAT-file")


def test_module_never_leaks_warnings(tmp_path: Path, seed_mat: Path) -> None:
    # Duplicate variable names make scipy warn; the loader must keep that inside.
    data = seed_mat.read_bytes()
    doubled = data + data[128:]
    path = write(tmp_path / "dup.mat", doubled)
    err = raises_path_error(path, "holds several paths")
    assert err.field == "file"


class TestMatXYVariables:
    """MATLAB's ``save f.mat x y``: the path is the two vectors."""

    @pytest.mark.parametrize("shape", [(1, -1), (-1, 1)])
    def test_x_and_y_vectors_are_the_path(self, tmp_path: Path, shape: tuple[int, int]) -> None:
        x = np.array([0.0, 1.0, 1.0, 0.0]).reshape(shape)
        y = np.array([0.0, 0.0, 1.0, 1.0]).reshape(shape)
        path = savemat(tmp_path / "xy.mat", {"x": x, "y": y, "speed": 0.3})
        np.testing.assert_array_equal(load_path_file(path), SQUARE)

    def test_x_and_y_of_different_lengths_are_refused(self, tmp_path: Path) -> None:
        path = savemat(tmp_path / "xy.mat", {"x": np.array([[0.0, 1.0, 2.0]]), "y": np.zeros(2)})
        err = raises_path_error(path, "x has 3 values but y has 2")
        assert err.field == "waypoints"

    def test_non_finite_x_is_refused(self, tmp_path: Path) -> None:
        x = np.array([[0.0, np.nan, 2.0]])
        path = savemat(tmp_path / "xy.mat", {"x": x, "y": np.zeros((1, 3))})
        raises_path_error(path, "finite")

    def test_a_path_variable_wins_over_x_and_y(self, tmp_path: Path) -> None:
        path = savemat(
            tmp_path / "xy.mat",
            {
                "rover_path1": rover_struct("rover_path1", [0, 1, 1, 0], [0, 0, 1, 1]),
                "x": np.array([[5.0, 6.0]]),
                "y": np.array([[5.0, 6.0]]),
            },
        )
        np.testing.assert_array_equal(load_path_file(path), SQUARE)

    def test_only_x_says_what_a_path_can_be(self, tmp_path: Path) -> None:
        path = savemat(tmp_path / "x.mat", {"x": np.array([[0.0, 1.0, 2.0]])})
        raises_path_error(path, "holds no path: .* or numeric vectors x and y")
