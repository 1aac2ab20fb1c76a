"""Tests for server.path_files.waypoints: validate_waypoints."""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import pytest

from server.path_files import DEFAULT_MAX_POINTS, PathError, validate_waypoints
from tests.path_files.helpers import SQUARE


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
