"""Tests for server.path_files.errors: PathError."""

from __future__ import annotations

import pickle

from server.path_files import PathError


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
