"""Fixtures for the server.path_files tests."""

from __future__ import annotations

from pathlib import Path

import pytest

from tests.path_files.helpers import rover_struct, savemat


@pytest.fixture
def seed_mat(tmp_path: Path) -> Path:
    """A .mat with the seed's layout: two rover_path structs."""
    return savemat(
        tmp_path / "target_path.mat",
        {
            "rover_path1": rover_struct("rover_path1", [0, 1, 2, 3], [0, 1, 0, 1]),
            "rover_path2": rover_struct("rover_path2", [10, 11, 12], [5, 6, 7]),
        },
    )
