"""The arm scheduler's modes: their names and codes, and the waypoint each one moves to.

The seed's 13 modes in order (home → undock → above sample → at sample → pick → back up →
approach storage → storage → drop → back → pre-home → home → done), with ``off`` before the
arm phase and ``failed`` after a stuck one. Rows of the joint-space waypoint array: W1 home,
W2 undock, W3 above sample, W4 at sample, W5 approach storage, W6 storage, W7 pre-home.
"""

from __future__ import annotations

ARM_MODES: tuple[str, ...] = (
    "off",
    "home",
    "undock",
    "above_sample",
    "at_sample",
    "pick",
    "back_up",
    "approach_storage",
    "storage",
    "drop",
    "back",
    "pre_home",
    "home_return",
    "done",
    "failed",
)
"""Arm mode names; the index is the numeric mode code (0 = arm phase not started)."""

MODE_OFF = ARM_MODES.index("off")
MODE_HOME = ARM_MODES.index("home")
MODE_PICK = ARM_MODES.index("pick")
MODE_DROP = ARM_MODES.index("drop")
MODE_DONE = ARM_MODES.index("done")
MODE_FAILED = ARM_MODES.index("failed")

N_WAYPOINTS = 7
"""Rows of the joint-space waypoint array: W1 home … W7 pre-home."""

ARM_MODE_TARGETS: dict[int, int] = {
    ARM_MODES.index("home"): 0,  # W1
    ARM_MODES.index("undock"): 1,  # W2
    ARM_MODES.index("above_sample"): 2,  # W3
    ARM_MODES.index("at_sample"): 3,  # W4
    ARM_MODES.index("pick"): 3,  # W4, hold until grasped
    ARM_MODES.index("back_up"): 2,  # W3
    ARM_MODES.index("approach_storage"): 4,  # W5
    ARM_MODES.index("storage"): 5,  # W6
    ARM_MODES.index("drop"): 5,  # W6, hold until released
    ARM_MODES.index("back"): 4,  # W5
    ARM_MODES.index("pre_home"): 6,  # W7
    ARM_MODES.index("home_return"): 0,  # W1
}
"""Mode code → waypoint row index (0-based: row 0 is W1) for every moving mode."""

HOLD_MODES = frozenset({MODE_PICK, MODE_DROP})
"""Modes that hold their target until the grasp (pick) or the release (drop)."""
CARRY_MODES = frozenset(
    ARM_MODES.index(name) for name in ("pick", "back_up", "approach_storage", "storage")
)
"""Modes in which the gripper carries the sample."""
LOSS_CHECK_MODES = frozenset(
    ARM_MODES.index(name) for name in ("back_up", "approach_storage", "storage")
)
"""Modes in which losing the sample fails the phase."""
