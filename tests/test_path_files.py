"""Tests for server.path_files: desired-path input from CSV/TXT, JSON and MAT files."""

from __future__ import annotations

import io
import math
import os
import pickle
import struct
from pathlib import Path
from typing import Any

import numpy as np
import pytest
import scipy.io
import scipy.sparse

from server.path_files import (
    DEFAULT_MAX_POINTS,
    SUPPORTED_SUFFIXES,
    PathError,
    dump_path_csv,
    load_path_file,
    validate_waypoints,
)

REPO = Path(__file__).resolve().parents[1]
SQUARE = [[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]]


def _col(values: Any) -> np.ndarray:
    """A MATLAB column vector."""
    return np.asarray(values, dtype=np.float64).reshape(-1, 1)


def _rover_struct(name: str, x: Any, y: Any) -> dict[str, Any]:
    """A struct laid out like the seed's target_path.mat entries."""
    return {
        "x": _col(x),
        "y": _col(y),
        "z": _col(np.zeros(len(x))),
        "t0": {"yaw": 0.05},
        "name": name,
        "Offset_vis_z": 0.1,
    }


def _write(path: Path, content: str | bytes) -> Path:
    """Write text (UTF-8) or bytes to path and return it."""
    if isinstance(content, bytes):
        path.write_bytes(content)
    else:
        path.write_text(content, encoding="utf-8")
    return path


def _savemat(path: Path, variables: dict[str, Any], **kwargs: Any) -> Path:
    """savemat into path and return it."""
    scipy.io.savemat(path, variables, **kwargs)
    return path


def _raises(spec: str | os.PathLike[str], match: str, **kwargs: Any) -> PathError:
    """load_path_file must raise a one-line PathError naming the file and matching ``match``."""
    with pytest.raises(PathError, match=match) as info:
        load_path_file(spec, **kwargs)
    err = info.value
    assert "\n" not in str(err)
    assert str(err) == err.message
    assert os.path.basename(os.fspath(spec)).split(":")[0] in str(err)
    return err


@pytest.fixture
def seed_mat(tmp_path: Path) -> Path:
    """A .mat with the seed's layout: two rover_path structs."""
    return _savemat(
        tmp_path / "target_path.mat",
        {
            "rover_path1": _rover_struct("rover_path1", [0, 1, 2, 3], [0, 1, 0, 1]),
            "rover_path2": _rover_struct("rover_path2", [10, 11, 12], [5, 6, 7]),
        },
    )


# --------------------------------------------------------------------------- validate


class TestValidateWaypoints:
    def test_returns_fresh_n_by_2_float64(self) -> None:
        source = np.array([[0, 0], [3, 4]], dtype=np.int32)
        result = validate_waypoints(source)
        assert result.dtype == np.float64
        assert result.shape == (2, 2)
        assert not np.shares_memory(result, source)
        np.testing.assert_array_equal(result, [[0.0, 0.0], [3.0, 4.0]])

    def test_float64_input_is_copied(self) -> None:
        source = np.array(SQUARE)
        result = validate_waypoints(source)
        result[0, 0] = 99.0
        assert source[0, 0] == 0.0

    def test_z_is_dropped_and_rows_may_mix_2_and_3_values(self) -> None:
        points: Any = [(0, 0, 5.0), [1.5, 2], np.array([3.0, 4.0, 1.0])]
        result = validate_waypoints(points)
        np.testing.assert_array_equal(result, [[0.0, 0.0], [1.5, 2.0], [3.0, 4.0]])

    def test_accepts_numpy_scalars(self) -> None:
        points: Any = [[np.float32(1.5), np.int64(2)], [np.float64(3), 4]]
        result = validate_waypoints(points)
        np.testing.assert_array_equal(result, [[1.5, 2.0], [3.0, 4.0]])

    @pytest.mark.parametrize("bad", ["1.0", None, [1.0], {"x": 1}])
    def test_refuses_non_numeric_value_with_index(self, bad: Any) -> None:
        with pytest.raises(PathError, match=r"waypoint 1: .* is not a number") as info:
            validate_waypoints([[0.0, 0.0], [1.0, bad]])
        assert info.value.field == "waypoints"
        assert info.value.index == 1

    @pytest.mark.parametrize("flag", [True, False, np.bool_(True)])
    def test_refuses_booleans_in_lists(self, flag: Any) -> None:
        with pytest.raises(PathError, match="boolean, not a number") as info:
            validate_waypoints([[0.0, 0.0], [1.0, 1.0], [flag, 2.0]])
        assert info.value.index == 2

    def test_refuses_boolean_array(self) -> None:
        with pytest.raises(PathError, match="not booleans"):
            validate_waypoints(np.array([[True, False], [False, True]]))

    def test_refuses_string_and_complex_arrays(self) -> None:
        with pytest.raises(PathError, match="must be numbers"):
            validate_waypoints(np.array([["0", "0"], ["1", "1"]]))
        with pytest.raises(PathError, match="complex"):
            validate_waypoints(np.array([[0, 0], [1j, 1]]))

    @pytest.mark.parametrize("row", [[1.0], [1.0, 2.0, 3.0, 4.0]])
    def test_refuses_rows_of_wrong_length_with_index(self, row: list[float]) -> None:
        with pytest.raises(PathError, match=r"waypoint 1 has \d values") as info:
            validate_waypoints([[0.0, 0.0], row])
        assert info.value.index == 1

    @pytest.mark.parametrize(
        "points",
        [np.zeros(4), np.zeros((3, 4)), np.zeros((2, 2, 2)), np.zeros((5, 1))],
    )
    def test_refuses_wrong_array_shapes(self, points: np.ndarray) -> None:
        with pytest.raises(PathError, match=r"shape \(N, 2\) or \(N, 3\)"):
            validate_waypoints(points)

    @pytest.mark.parametrize("points", [3.0, "0,0;1,1", b"\x00", {"x": [0, 1], "y": [0, 1]}])
    def test_refuses_non_sequences(self, points: Any) -> None:
        with pytest.raises(PathError, match="waypoints must be"):
            validate_waypoints(points)

    def test_refuses_a_point_that_is_not_a_row(self) -> None:
        with pytest.raises(PathError, match="waypoint 0 must be a list") as info:
            validate_waypoints([1.0, 2.0])
        assert info.value.index == 0

    @pytest.mark.parametrize(("bad", "axis"), [(math.nan, "x"), (math.inf, "y"), (-math.inf, "z")])
    def test_refuses_non_finite_with_index(self, bad: float, axis: str) -> None:
        row = {"x": [bad, 0.0, 0.0], "y": [2.0, bad, 0.0], "z": [2.0, 2.0, bad]}[axis]
        with pytest.raises(PathError, match=rf"waypoint 2: {axis} is .*not allowed") as info:
            validate_waypoints([[0.0, 0.0, 0.0], [1.0, 1.0, 0.0], row])
        assert info.value.index == 2
        assert info.value.field == "waypoints"

    def test_refuses_nan_in_array(self) -> None:
        points = np.array(SQUARE)
        points[3, 1] = np.nan
        with pytest.raises(PathError, match="waypoint 3") as info:
            validate_waypoints(points)
        assert info.value.index == 3

    @pytest.mark.parametrize("points", [[], [[1.0, 2.0]], np.zeros((0, 2)), np.zeros(0)])
    def test_refuses_fewer_than_two_points(self, points: Any) -> None:
        with pytest.raises(PathError, match="at least 2 waypoints") as info:
            validate_waypoints(points)
        assert info.value.index is None

    def test_refuses_too_many_points(self) -> None:
        line = [[float(i), 0.0] for i in range(5)]
        assert validate_waypoints(line, max_points=5).shape == (5, 2)
        with pytest.raises(PathError, match="at most 4 waypoints, got 5"):
            validate_waypoints(line, max_points=4)
        with pytest.raises(PathError, match=f"at most {DEFAULT_MAX_POINTS}"):
            validate_waypoints(np.arange(2.0 * (DEFAULT_MAX_POINTS + 1)).reshape(-1, 2))

    def test_max_points_must_allow_a_path(self) -> None:
        with pytest.raises(ValueError, match="max_points"):
            validate_waypoints(SQUARE, max_points=1)

    def test_refuses_repeated_consecutive_point_with_index(self) -> None:
        points = [[0.0, 0.0], [1.0, 1.0], [1.0, 1.0 + 4e-7], [2.0, 2.0]]
        with pytest.raises(PathError, match="waypoint 2 repeats waypoint 1") as info:
            validate_waypoints(points)
        assert info.value.index == 2

    def test_repeat_is_judged_in_xy_only(self) -> None:
        with pytest.raises(PathError, match="waypoint 1 repeats") as info:
            validate_waypoints([[0.0, 0.0, 0.0], [0.0, 0.0, 1.0]])
        assert info.value.index == 1

    def test_accepts_close_but_distinct_and_non_consecutive_repeats(self) -> None:
        points = [[0.0, 0.0], [2e-6, 0.0], [1.0, 0.0], [0.0, 0.0]]
        assert validate_waypoints(points).shape == (4, 2)

    def test_huge_finite_coordinates_emit_no_warning(self) -> None:
        assert validate_waypoints([[-1e308, 0.0], [1e308, 0.0]]).shape == (2, 2)


class TestPathError:
    def test_is_value_error_with_attributes(self) -> None:
        err = PathError("bad waypoint", "waypoints", 3)
        assert isinstance(err, ValueError)
        assert (err.message, err.field, err.index) == ("bad waypoint", "waypoints", 3)
        assert str(err) == "bad waypoint"

    def test_defaults_and_single_line(self) -> None:
        err = PathError("first\nsecond\r\nthird")
        assert str(err) == "first second third"
        assert err.field is None
        assert err.index is None

    def test_pickles(self) -> None:
        copy = pickle.loads(pickle.dumps(PathError("m", "file", 2)))
        assert (copy.message, copy.field, copy.index) == ("m", "file", 2)


# --------------------------------------------------------------------------- CSV / TXT


class TestCsv:
    def test_repo_path1_loads(self) -> None:
        points = load_path_file(REPO / "scenarios" / "paths" / "path1.csv")
        assert points.shape == (13, 2)
        np.testing.assert_array_equal(points[0], [57.93, 36.4895])

    @pytest.mark.parametrize(
        "text",
        [
            "0,0\n1,0\n1,1\n0,1\n",
            "0;0\n1;0\n1;1\n0;1\n",
            "0 0\n1\t0\n 1   1 \n0 1\n",
            "x,y\n0,0\n1,0\n1,1\n0,1\n",
            '"x_m","y_m"\n0,0\n1,0\n1,1\n0,1\n',
            "# rover path\n\nx [m], y [m], z [m]\n0, 0, 5\n\n1, 0, 5  # corner\n1,1,5\n0,1,5\n",
            "\ufeffX_M;Y_M\r\n0;0\r\n1;0\r\n1;1\r\n0;1\r\n",
            "0,0,\n1,0,\n,,\n1,1\n0,1\n",
        ],
    )
    def test_formats(self, tmp_path: Path, text: str) -> None:
        points = load_path_file(_write(tmp_path / "p.csv", text))
        np.testing.assert_array_equal(points, SQUARE)

    def test_header_named_columns_are_used(self, tmp_path: Path) -> None:
        text = "t,label,y_m,x_m\n0,a,0,0\n1,b,0,1\n2,c,1,1\n3,d,1,0\n"
        points = load_path_file(_write(tmp_path / "p.csv", text))
        np.testing.assert_array_equal(points, SQUARE)

    def test_index_column_with_empty_header_name(self, tmp_path: Path) -> None:
        text = ",x,y\n0,0,0\n1,1,0\n2,1,1\n3,0,1\n"
        np.testing.assert_array_equal(load_path_file(_write(tmp_path / "p.csv", text)), SQUARE)

    @pytest.mark.parametrize("name", ["path.txt", "PATH.CSV", "path.Txt"])
    def test_suffixes_are_case_insensitive(self, tmp_path: Path, name: str) -> None:
        points = load_path_file(_write(tmp_path / name, "0 0\n1 0\n1 1\n0 1\n"))
        np.testing.assert_array_equal(points, SQUARE)

    def test_accepts_str_spec_and_utf16_with_bom(self, tmp_path: Path) -> None:
        path = tmp_path / "p.txt"
        path.write_bytes("x\ty\r\n0\t0\r\n1\t0\r\n".encode("utf-16"))
        np.testing.assert_array_equal(load_path_file(str(path)), SQUARE[:2])

    @pytest.mark.parametrize("token", ["NaN", "nan", "Inf", "-inf", "1e400"])
    def test_non_finite_names_index_and_line(self, tmp_path: Path, token: str) -> None:
        path = _write(tmp_path / "p.csv", f"x,y\n0,0\n# note\n1,{token}\n2,2\n")
        err = _raises(path, r"line 4: waypoint 1: y is")
        assert (err.field, err.index) == ("waypoints", 1)

    def test_repeated_point_names_index_and_line(self, tmp_path: Path) -> None:
        err = _raises(_write(tmp_path / "p.csv", "0,0\n1,1\n1,1\n"), "line 3: waypoint 2 repeats")
        assert err.index == 2

    def test_one_point(self, tmp_path: Path) -> None:
        _raises(_write(tmp_path / "p.csv", "x,y\n1,2\n"), "at least 2 waypoints, got 1")

    def test_header_only(self, tmp_path: Path) -> None:
        err = _raises(_write(tmp_path / "p.csv", "x_m,y_m\n"), "has a header but no waypoints")
        assert err.field == "waypoints"

    def test_comments_only(self, tmp_path: Path) -> None:
        _raises(_write(tmp_path / "p.csv", "# nothing\n\n   \n"), "holds no waypoints")

    def test_bad_token_names_line(self, tmp_path: Path) -> None:
        err = _raises(
            _write(tmp_path / "p.csv", "0,0\n1,1\n2,abc\n"), "line 3: 'abc' is not a number"
        )
        assert err.index == 2

    def test_mixed_first_row_is_an_error_not_a_header(self, tmp_path: Path) -> None:
        _raises(_write(tmp_path / "p.csv", "0,0x\n1,1\n2,2\n"), "line 1: '0x' is not a number")

    def test_decimal_comma_hint(self, tmp_path: Path) -> None:
        _raises(_write(tmp_path / "p.csv", "0;0\n1,5;2\n"), "decimal separator")

    def test_empty_field(self, tmp_path: Path) -> None:
        _raises(_write(tmp_path / "p.csv", "0,0\n1,,2\n"), "line 2: empty value")

    def test_wrong_number_of_values(self, tmp_path: Path) -> None:
        _raises(_write(tmp_path / "p.csv", "0 0\n1 1 1 1\n"), r"line 2: 4 values; expected 2")
        _raises(
            _write(tmp_path / "q.csv", "x,y,z\n0,0,0\n1,1\n"), "line 3: 2 values but the header"
        )

    def test_second_header_is_an_error(self, tmp_path: Path) -> None:
        _raises(_write(tmp_path / "p.csv", "x,y\nm,m\n0,0\n1,1\n"), "line 2: 'm' is not a number")

    def test_too_many_rows_stops_early(self, tmp_path: Path) -> None:
        rows = "".join(f"{i},0\n" for i in range(DEFAULT_MAX_POINTS + 1))
        _raises(_write(tmp_path / "p.csv", rows), f"at most {DEFAULT_MAX_POINTS} waypoints")

    def test_not_utf8(self, tmp_path: Path) -> None:
        _raises(_write(tmp_path / "p.csv", b"x,y\n0,0\n\xff\xfe\xfa,1\n"), "not UTF-8 text")

    def test_binary_garbage(self, tmp_path: Path) -> None:
        _raises(_write(tmp_path / "p.txt", b"\x00\x01\x02\x03garbage"), "not a text file")


# --------------------------------------------------------------------------- JSON


class TestJson:
    @pytest.mark.parametrize(
        "text",
        [
            "[[0, 0], [1, 0], [1, 1], [0, 1]]",
            "[[0, 0, 2.5], [1, 0, 2.5], [1, 1, 2.5], [0, 1, 2.5]]",
            '{"name": "square", "waypoints": [[0, 0], [1, 0], [1, 1], [0, 1]]}',
            '[{"x": 0, "y": 0}, {"x": 1, "y": 0, "z": 3}, {"x_m": 1, "y_m": 1}, {"y": 1, "x": 0}]',
            '{"waypoints": [{"x": 0, "y": 0}, {"x": 1, "y": 0}, {"x": 1, "y": 1}, [0, 1]]}',
            '{"x": [0, 1, 1, 0], "y": [0, 0, 1, 1]}',
        ],
    )
    def test_formats(self, tmp_path: Path, text: str) -> None:
        np.testing.assert_array_equal(load_path_file(_write(tmp_path / "p.json", text)), SQUARE)

    @pytest.mark.parametrize("token", ["NaN", "Infinity", "-Infinity"])
    def test_refuses_nan_and_infinity_tokens(self, tmp_path: Path, token: str) -> None:
        path = _write(tmp_path / "p.json", f"[[0, 0], [1, {token}]]")
        err = _raises(path, f"{token} is not a valid JSON number")
        assert err.field == "file"

    @pytest.mark.parametrize("number", ["1e400", "-1e400", "1" + "0" * 400])
    def test_refuses_numbers_that_overflow(self, tmp_path: Path, number: str) -> None:
        _raises(_write(tmp_path / "p.json", f"[[0, 0], [{number}, 1]]"), "out of range")

    def test_refuses_booleans(self, tmp_path: Path) -> None:
        err = _raises(_write(tmp_path / "p.json", "[[0, 0], [1, 1], [true, 2]]"), "boolean")
        assert (err.field, err.index) == ("waypoints", 2)
        err = _raises(
            _write(tmp_path / "q.json", '[{"x": 0, "y": 0}, {"x": false, "y": 1}]'), "boolean"
        )
        assert err.index == 1

    def test_refuses_strings_and_nulls(self, tmp_path: Path) -> None:
        err = _raises(_write(tmp_path / "p.json", '[[0, 0], ["1", 1]]'), "'1' is not a number")
        assert err.index == 1
        _raises(_write(tmp_path / "q.json", "[[0, 0], [null, 1]]"), "None is not a number")

    def test_one_point_and_repeats(self, tmp_path: Path) -> None:
        _raises(_write(tmp_path / "p.json", "[[1, 2]]"), "at least 2 waypoints")
        err = _raises(_write(tmp_path / "q.json", "[[0, 0], [1, 2], [1, 2]]"), "waypoint 2 repeats")
        assert err.index == 2

    def test_too_many_points(self, tmp_path: Path) -> None:
        text = "[" + ",".join(f"[{i}, 0]" for i in range(DEFAULT_MAX_POINTS + 1)) + "]"
        _raises(_write(tmp_path / "p.json", text), f"at most {DEFAULT_MAX_POINTS} waypoints")

    def test_malformed(self, tmp_path: Path) -> None:
        _raises(_write(tmp_path / "p.json", "[[0, 0], [1, 1]"), "invalid JSON: .* line 1 column")
        _raises(_write(tmp_path / "q.json", "[" * 100_000 + "]" * 100_000), "invalid JSON")

    @pytest.mark.parametrize(
        ("text", "match"),
        [
            ('"0,0;1,1"', "expected a JSON list of waypoints, got a string"),
            ('{"points": [[0, 0], [1, 1]]}', "needs a 'waypoints' list"),
            ('{"waypoints": 3}', "expected a JSON list of waypoints, got a number"),
            ('[{"x": 0, "y": 0}, {"x": 1}]', "waypoint 1 has no 'y' key"),
            ('{"x": [0, 1, 2], "y": [0, 1]}', "'x' has 3 values but 'y' has 2"),
        ],
    )
    def test_wrong_structure(self, tmp_path: Path, text: str, match: str) -> None:
        _raises(_write(tmp_path / "p.json", text), match)


# --------------------------------------------------------------------------- MAT


class TestMat:
    def test_seed_layout_needs_a_name(self, seed_mat: Path) -> None:
        err = _raises(
            seed_mat,
            r"holds several paths \(rover_path1, rover_path2\): choose one with FILE\.mat:NAME",
        )
        assert err.field == "file"

    def test_seed_layout_pick_by_name(self, seed_mat: Path) -> None:
        first = load_path_file(f"{seed_mat}:rover_path1")
        np.testing.assert_array_equal(first, [[0, 0], [1, 1], [2, 0], [3, 1]])
        second = load_path_file(f"{seed_mat}:rover_path2")
        np.testing.assert_array_equal(second, [[10, 5], [11, 6], [12, 7]])

    def test_unknown_name_lists_available(self, seed_mat: Path) -> None:
        err = _raises(
            f"{seed_mat}:rover_path3", r"no variable 'rover_path3'.*rover_path1, rover_path2"
        )
        assert err.field == "file"

    def test_empty_name(self, seed_mat: Path) -> None:
        _raises(f"{seed_mat}:", "no variable name after ':'")

    def test_single_struct_with_row_vectors_compressed(self, tmp_path: Path) -> None:
        path = _savemat(
            tmp_path / "one.MAT",
            {"only": {"x": np.array([[0.0, 1.0, 1.0, 0.0]]), "y": np.array([[0.0, 0, 1, 1]])}},
            do_compression=True,
        )
        np.testing.assert_array_equal(load_path_file(path), SQUARE)

    def test_single_seed_struct_among_other_variables(self, tmp_path: Path) -> None:
        path = _savemat(
            tmp_path / "p.mat",
            {
                "rover_path1": _rover_struct("rover_path1", [0, 1, 1, 0], [0, 0, 1, 1]),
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
        path = _savemat(tmp_path / "m.mat", {"wp": matrix})
        np.testing.assert_array_equal(load_path_file(path), SQUARE)
        np.testing.assert_array_equal(load_path_file(f"{path}:wp"), SQUARE)

    def test_integer_matrix_and_v4_file(self, tmp_path: Path) -> None:
        ints = _savemat(tmp_path / "i.mat", {"wp": np.array(SQUARE, dtype=np.int16)})
        np.testing.assert_array_equal(load_path_file(ints), SQUARE)
        v4 = _savemat(tmp_path / "v4.mat", {"wp": np.array(SQUARE)}, format="4")
        np.testing.assert_array_equal(load_path_file(v4), SQUARE)

    def test_path_object_spec_with_name(self, seed_mat: Path) -> None:
        spec = Path(f"{seed_mat}:rover_path2")
        assert load_path_file(spec).shape == (3, 2)

    @pytest.mark.skipif(os.name == "nt", reason="colons are not allowed in Windows file names")
    def test_colons_in_directory_names(self, tmp_path: Path) -> None:
        folder = tmp_path / "run:3"
        folder.mkdir()
        path = _savemat(
            folder / "p.mat",
            {"a": _rover_struct("a", [0, 1], [0, 0]), "b": _rover_struct("b", [5, 6], [0, 0])},
        )
        np.testing.assert_array_equal(load_path_file(f"{path}:b"), [[5, 0], [6, 0]])
        csv = _write(folder / "p.csv", "0,0\n1,1\n")
        assert load_path_file(str(csv)).shape == (2, 2)

    def test_validation_errors_name_the_variable(self, tmp_path: Path) -> None:
        path = _savemat(tmp_path / "p.mat", {"rp": _rover_struct("rp", [0, 1, 1], [0, 2, 2])})
        err = _raises(path, r"p\.mat:rp: waypoint 2 repeats waypoint 1")
        assert (err.field, err.index) == ("waypoints", 2)
        nan = _savemat(tmp_path / "n.mat", {"rp": _rover_struct("rp", [0, np.nan], [0, 1])})
        assert _raises(nan, "waypoint 1: x is nan").index == 1

    def test_one_point_struct(self, tmp_path: Path) -> None:
        _raises(_savemat(tmp_path / "p.mat", {"rp": {"x": 1.0, "y": 2.0}}), "at least 2 waypoints")

    def test_no_path_in_file(self, tmp_path: Path) -> None:
        path = _savemat(tmp_path / "p.mat", {"speed": 0.3, "note": "hello"})
        _raises(path, r"holds no path.*\(variables: speed, note\)")
        _raises(f"{path}:note", "is not a path: .* got a 1 char array")

    def test_struct_without_y(self, tmp_path: Path) -> None:
        path = _savemat(tmp_path / "p.mat", {"rp": {"x": _col([0, 1]), "h": _col([0, 1])}})
        _raises(path, "holds no path")
        _raises(f"{path}:rp", r"struct has no field 'y' \(fields: x, h\)")

    def test_mismatched_field_lengths(self, tmp_path: Path) -> None:
        path = _savemat(tmp_path / "p.mat", {"rp": {"x": _col([0, 1, 2]), "y": _col([0, 1])}})
        _raises(path, "x has 3 values but y has 2")

    def test_strings_where_numbers_should_be(self, tmp_path: Path) -> None:
        strings = np.array(["0", "1", "2"], dtype=object).reshape(-1, 1)
        path = _savemat(tmp_path / "p.mat", {"rp": {"x": strings, "y": _col([0, 1, 2])}})
        _raises(f"{path}:rp", "field x must be a numeric vector, got a 3x1 cell array")
        text = _savemat(tmp_path / "t.mat", {"rp": {"x": "abc", "y": "def"}})
        _raises(text, "field x must be a numeric vector, got a 1 char array")

    def test_matrix_field_is_not_a_vector(self, tmp_path: Path) -> None:
        path = _savemat(tmp_path / "p.mat", {"rp": {"x": np.ones((3, 3)), "y": _col([0, 1, 2])}})
        _raises(path, "field x must be a vector, got a 3x3 numeric array")

    def test_nested_cells(self, tmp_path: Path) -> None:
        inner = np.empty((1, 2), dtype=object)
        inner[0, 0], inner[0, 1] = np.array(SQUARE), "label"
        outer = np.empty((1, 1), dtype=object)
        outer[0, 0] = inner
        path = _savemat(tmp_path / "p.mat", {"c": outer})
        _raises(path, "holds no path")
        _raises(f"{path}:c", "is not a path: .* got a 1x1 cell array")

    def test_struct_array_logical_sparse_and_complex_are_not_paths(self, tmp_path: Path) -> None:
        structs = np.empty((1, 2), dtype=[("x", object), ("y", object)])  # a struct array
        structs[0, 0] = (_col([0, 1]), _col([0, 1]))
        structs[0, 1] = (_col([2, 3]), _col([2, 3]))
        path = _savemat(
            tmp_path / "p.mat",
            {
                "arr": structs,
                "flags": np.array([[True, False], [False, True]]),
                "sp": scipy.sparse.csc_array(np.array(SQUARE)),
                "cx": np.array(SQUARE) * (1 + 1j),
            },
        )
        _raises(path, "holds no path")
        _raises(f"{path}:arr", "got a 1x2 struct array")
        _raises(f"{path}:flags", "got a 2x2 logical array")
        _raises(f"{path}:sp", "got a sparse matrix")
        _raises(f"{path}:cx", "got a 4x2 complex array")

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
        err = _raises(
            _write(tmp_path / "v73.mat", data),
            r"MATLAB v7\.3 \(HDF5\) files are not supported; save with -v7",
        )
        assert err.field == "file"

    @pytest.mark.parametrize("seed", range(8))
    def test_garbage_bytes(self, tmp_path: Path, seed: int) -> None:
        data = np.random.default_rng(seed).integers(0, 256, 2048, dtype=np.uint8).tobytes()
        if seed % 2:  # a plausible v5 header followed by garbage
            data = b"MATLAB 5.0 MAT-file".ljust(124, b" ") + b"\x00\x01IM" + data
        _raises(_write(tmp_path / "g.mat", data), "MAT-file")

    def test_tiny_and_truncated_files(self, tmp_path: Path, seed_mat: Path) -> None:
        _raises(_write(tmp_path / "t.mat", b"MATLAB"), "not a MATLAB MAT-file")
        data = seed_mat.read_bytes()
        for cut in (130, len(data) // 2, len(data) - 3):
            _raises(_write(tmp_path / "cut.mat", data[:cut]), "not a readable MAT-file")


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
        _raises(_write(tmp_path / "p.mat", bytes(data)), "unsupported numeric data type 99")

    def test_huge_dimensions_claimed_for_a_cell(self, tmp_path: Path) -> None:
        cell = np.empty((1, 2), dtype=object)
        cell[0, 0], cell[0, 1] = 1.0, 2.0
        data = _mat_bytes({"c": cell})
        at = data.index(struct.pack("<IIii", 5, 8, 1, 2), 128)  # the dimensions element
        struct.pack_into("<ii", data, at + 8, 50_000, 50_000)
        _raises(_write(tmp_path / "p.mat", bytes(data)), "nested arrays")

    def test_huge_dimensions_claimed_for_an_empty_char_array(self, tmp_path: Path) -> None:
        data = _mat_bytes({"s": np.array(["ab"])})
        at = data.index(struct.pack("<IIii", 5, 8, 1, 2), 128)
        struct.pack_into("<ii", data, at + 8, 60_000, 60_000)
        chars = data.index(struct.pack("<HH", 16, 2), at)  # small element holding 'ab'
        struct.pack_into("<II", data, chars, 16, 0)
        _raises(_write(tmp_path / "p.mat", bytes(data)), "claims 3600000000 characters")

    def test_huge_dimensions_claimed_for_a_numeric_array(self, tmp_path: Path) -> None:
        data = _mat_bytes({"a": np.array(SQUARE)})
        at = data.index(struct.pack("<IIii", 5, 8, 4, 2), 128)
        struct.pack_into("<ii", data, at + 8, 2**31 - 1, 2**31 - 1)
        _raises(_write(tmp_path / "p.mat", bytes(data)), "not a readable MAT-file")

    def test_deep_nesting(self, tmp_path: Path) -> None:
        value: Any = np.array(SQUARE)
        for _ in range(100):
            cell = np.empty((1, 1), dtype=object)
            cell[0, 0] = value
            value = cell
        path = _write(tmp_path / "p.mat", bytes(_mat_bytes({"deep": value})))
        _raises(path, "nested more than 64 levels deep")

    def test_decompression_bomb(self, tmp_path: Path) -> None:
        path = _savemat(
            tmp_path / "p.mat", {"z": np.zeros((4_000_000, 1), np.uint8)}, do_compression=True
        )
        assert path.stat().st_size < 100_000
        _raises(path, "inflate beyond the size limit", max_bytes=100_000)

    def test_bad_compressed_stream(self, tmp_path: Path) -> None:
        header = b"MATLAB 5.0 MAT-file".ljust(116, b" ") + bytes(8) + b"\x00\x01IM"
        data = header + struct.pack("<II", 15, 16) + b"not zlib at all!"
        _raises(_write(tmp_path / "p.mat", data), "corrupt compressed data")


# --------------------------------------------------------------------------- files


class TestFiles:
    def test_missing_file(self, tmp_path: Path) -> None:
        err = _raises(tmp_path / "absent.csv", "no such file")
        assert (err.field, err.index) == ("file", None)

    def test_directory(self, tmp_path: Path) -> None:
        (tmp_path / "dir.csv").mkdir()
        _raises(tmp_path / "dir.csv", "is a directory")

    @pytest.mark.parametrize("name", ["p.xlsx", "p", "p.csv.bak", "p.json:rover"])
    def test_unsupported_suffix_names_supported_ones(self, tmp_path: Path, name: str) -> None:
        err = _raises(
            _write(tmp_path / "x.csv", "0,0\n1,1\n").with_name(name), "unsupported file type"
        )
        for suffix in SUPPORTED_SUFFIXES:
            assert suffix in str(err)

    def test_empty_file(self, tmp_path: Path) -> None:
        for name in ("e.csv", "e.json", "e.mat"):
            _raises(_write(tmp_path / name, b""), "is empty")

    def test_too_large_is_checked_before_reading(self, tmp_path: Path) -> None:
        path = tmp_path / "big.csv"
        with path.open("wb") as fh:  # a sparse file: large, but nothing written
            fh.truncate(17 * 2**20)
        _raises(path, f"is {17 * 2**20} bytes; the limit is {16 * 2**20} bytes")
        small = _write(tmp_path / "small.csv", "0,0\n1,1\n")
        _raises(small, "is 8 bytes; the limit is 4 bytes", max_bytes=4)

    @pytest.mark.skipif(not hasattr(os, "mkfifo"), reason="needs FIFOs")
    def test_fifo_is_refused_without_blocking(self, tmp_path: Path) -> None:
        fifo = tmp_path / "pipe.csv"
        os.mkfifo(fifo)
        _raises(fifo, "not a regular file")

    @pytest.mark.skipif(
        os.name == "nt" or (hasattr(os, "geteuid") and os.geteuid() == 0),
        reason="needs POSIX permissions and a non-root user",
    )
    def test_unreadable(self, tmp_path: Path) -> None:
        path = _write(tmp_path / "p.csv", "0,0\n1,1\n")
        path.chmod(0)
        try:
            _raises(path, "permission denied")
        finally:
            path.chmod(0o600)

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


def test_module_never_leaks_warnings(tmp_path: Path, seed_mat: Path) -> None:
    # Duplicate variable names make scipy warn; the loader must keep that inside.
    data = seed_mat.read_bytes()
    doubled = data + data[128:]
    path = _write(tmp_path / "dup.mat", doubled)
    err = _raises(path, "holds several paths")
    assert err.field == "file"
