"""The arm's joint loops: one PID per joint on the trajectory, plus gravity feed-forward.

τ = PID(q_cmd − q, q̇_cmd − q̇) + τ_g, clipped to the motors' ratings [N·m]. The seed drives
the joints with PIDs alone; the feed-forward τ_g (the gravity and bias torques the caller
computes from the model) lets the loops track the 5–8 s segments within a fraction of the
seed's 0.5° tolerance at 50 Hz.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from server.control.pid import PidBank

N_JOINTS = 6


@dataclass(frozen=True)
class ArmGains:
    """Joint PID gains per joint q1 … q6 [N·m/rad, N·m/(rad·s), N·m·s/rad].

    The seed's Kp 200, Ki 50, Kd 5–20 are a start; at 50 Hz each loop must keep
    Kd·dt/J < 2 for its joint's inertia J (armature included), so the light wrist joints get
    smaller gains than the shoulder and elbow.
    """

    kp: tuple[float, ...] = (600.0, 800.0, 600.0, 60.0, 60.0, 40.0)
    ki: tuple[float, ...] = (150.0, 200.0, 150.0, 30.0, 30.0, 20.0)
    kd: tuple[float, ...] = (80.0, 100.0, 80.0, 8.0, 8.0, 6.0)


class ArmJointControl:
    """Six joint PIDs with the trajectory's velocity as the D-term reference."""

    def __init__(self, gains: ArmGains, torque_limits: NDArray[np.float64], dt: float) -> None:
        self.limits = np.asarray(torque_limits, dtype=np.float64)
        self.pid = PidBank(
            np.asarray(gains.kp),
            np.asarray(gains.ki),
            np.asarray(gains.kd),
            self.limits,
            dt,
            n=N_JOINTS,
        )
        self._e = np.zeros(N_JOINTS)
        self._r = np.zeros(N_JOINTS)

    def reset(self) -> None:
        """Forget the integrators."""
        self.pid.reset()

    def torques(
        self,
        q_cmd: NDArray[np.float64],
        qd_cmd: NDArray[np.float64],
        q: NDArray[np.float64],
        qd: NDArray[np.float64],
        feedforward: NDArray[np.float64],
    ) -> NDArray[np.float64]:
        """Joint torques [N·m] for one control step."""
        np.subtract(q_cmd, q, out=self._e)
        np.subtract(qd_cmd, qd, out=self._r)
        tau: NDArray[np.float64] = np.clip(
            self.pid.step(self._e, self._r) + feedforward, -self.limits, self.limits
        )
        return tau
