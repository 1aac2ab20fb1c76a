"""Faults injected for real into the physics (tests only: the server serves them only with
its ``fault_injection`` setting). Simulation thread only."""

from __future__ import annotations

from typing import Final

from server.sim.rover_sim import RoverSim

HUGE_FORCE_N: Final = 1e15
"""Upward force on the chassis [N]: on 500 kg, ~2e12 m/s², far past MuJoCo's 1e10 limit on
accelerations, so the very next physics step diverges."""
LOCK_HALF_WIDTH_RAD: Final = 1e-3
"""A locked wheel's joint range: its angle at the lock ± this [rad] (a joint-limit
constraint, which holds against the drive motors without creeping)."""


def push_chassis(sim: RoverSim, force_n: float = HUGE_FORCE_N) -> None:
    """Apply ``force_n`` [N] upward on the chassis until the state is next restored."""
    sim.data.xfrc_applied[sim.ids.chassis_body, 2] = force_n


def lock_wheels(sim: RoverSim) -> None:
    """Lock the six drive joints where they are (until the rover is placed again)."""
    m, d = sim.model, sim.data
    joints = m.dof_jntid[sim.ids.drive_dof]
    q = d.qpos[sim.ids.drive_qpos]
    m.jnt_range[joints, 0] = q - LOCK_HALF_WIDTH_RAD
    m.jnt_range[joints, 1] = q + LOCK_HALF_WIDTH_RAD
    m.jnt_limited[joints] = True


def corrupt_controls(sim: RoverSim) -> None:
    """Write NaN into the whole control vector, after the safety gate wrote it."""
    sim.data.ctrl[:] = float("nan")
