"""Tests for server.path_files.json_format: JSON path files."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from server.path_files import DEFAULT_MAX_POINTS, load_path_file
from tests.path_files.helpers import SQUARE, raises_path_error, write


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
        np.testing.assert_array_equal(load_path_file(write(tmp_path / "p.json", text)), SQUARE)

    @pytest.mark.parametrize("token", ["NaN", "Infinity", "-Infinity"])
    def test_refuses_nan_and_infinity_tokens(self, tmp_path: Path, token: str) -> None:
        path = write(tmp_path / "p.json", f"[[0, 0], [1, {token}]]")
        err = raises_path_error(path, f"{token} is not a valid JSON number")
        assert err.field == "file"

    @pytest.mark.parametrize("number", ["1e400", "-1e400", "1" + "0" * 400])
    def test_refuses_numbers_that_overflow(self, tmp_path: Path, number: str) -> None:
        raises_path_error(write(tmp_path / "p.json", f"[[0, 0], [{number}, 1]]"), "out of range")

    def test_refuses_booleans(self, tmp_path: Path) -> None:
        err = raises_path_error(
            write(tmp_path / "p.json", "[[0, 0], [1, 1], [true, 2]]"), "boolean"
        )
        assert (err.field, err.index) == ("waypoints", 2)
        err = raises_path_error(
            write(tmp_path / "q.json", '[{"x": 0, "y": 0}, {"x": false, "y": 1}]'), "boolean"
        )
        assert err.index == 1

    def test_refuses_strings_and_nulls(self, tmp_path: Path) -> None:
        err = raises_path_error(
            write(tmp_path / "p.json", '[[0, 0], ["1", 1]]'), "'1' is not a number"
        )
        assert err.index == 1
        raises_path_error(write(tmp_path / "q.json", "[[0, 0], [null, 1]]"), "None is not a number")

    def test_one_point_and_repeats(self, tmp_path: Path) -> None:
        raises_path_error(write(tmp_path / "p.json", "[[1, 2]]"), "at least 2 waypoints")
        err = raises_path_error(
            write(tmp_path / "q.json", "[[0, 0], [1, 2], [1, 2]]"), "waypoint 2 repeats"
        )
        assert err.index == 2

    def test_too_many_points(self, tmp_path: Path) -> None:
        text = "[" + ",".join(f"[{i}, 0]" for i in range(DEFAULT_MAX_POINTS + 1)) + "]"
        raises_path_error(
            write(tmp_path / "p.json", text), f"at most {DEFAULT_MAX_POINTS} waypoints"
        )

    def test_malformed(self, tmp_path: Path) -> None:
        raises_path_error(
            write(tmp_path / "p.json", "[[0, 0], [1, 1]"), "invalid JSON: .* line 1 column"
        )
        raises_path_error(write(tmp_path / "q.json", "[" * 100_000 + "]" * 100_000), "invalid JSON")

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
        raises_path_error(write(tmp_path / "p.json", text), match)
