"""Commands other threads submit to the twin; the simulation thread applies them in order."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray


@dataclass(frozen=True)
class SetPath:
    """Replace the desired path with ``waypoints`` (N, 2) [m], validated beforehand."""

    waypoints: NDArray[np.float64]


@dataclass(frozen=True)
class SetSpeed:
    """Set the cruise speed [m/s], bounded to [0, v_max] by the caller."""

    speed_mps: float


@dataclass(frozen=True)
class StartMission:
    """Start driving the path from where the rover is."""


@dataclass(frozen=True)
class PauseMission:
    """Brake and hold; the mission can resume."""


@dataclass(frozen=True)
class ResumeMission:
    """Continue a paused mission."""


@dataclass(frozen=True)
class StopMission:
    """End the mission: brake and go idle."""


@dataclass(frozen=True)
class ResetMission:
    """Put the rover back at the start of the path, settled, and clear the run."""


@dataclass(frozen=True)
class StartPickup:
    """Run the arm sequence now, from where the rover stands (it must be stopped)."""


Command = (
    SetPath
    | SetSpeed
    | StartMission
    | PauseMission
    | ResumeMission
    | StopMission
    | ResetMission
    | StartPickup
)
