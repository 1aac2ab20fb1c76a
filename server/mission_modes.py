"""Names of the mission's modes and the arm scheduler's modes, shared by the twin and reports."""

from __future__ import annotations

from enum import StrEnum


class Mode(StrEnum):
    """What the twin is doing: the state a client sees."""

    IDLE = "idle"
    DRIVING = "driving"
    PAUSED = "paused"
    ARM = "arm"
    DONE = "done"
    FAILED = "failed"


ARM_MODES: tuple[str, ...] = ("off",)
"""The arm scheduler's modes by numeric code (the arm adds its own)."""
