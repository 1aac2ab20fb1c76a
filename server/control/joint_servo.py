"""The joint servo: one PID per motor, all joints in one vectorised step.

The path follower and the arm scheduler produce setpoints; this layer turns them into motor
torques, as a rover's motor controllers do. Loops, in motor order (drive wheels, steered
corners, arm joints):

- wheels: speed loop, e = ω_cmd − ω;
- corners: angle loop, e = δ_cmd − δ, with ė = −δ̇ for the D term;
- arm: angle loop on the trajectory, e = q_cmd − q, ė = q̇_cmd − q̇, plus the gravity and
  bias torques as feed-forward (the seed drives the arm with PIDs alone; the feed-forward
  keeps the 25 Hz loops well inside the seed's 0.5° tolerance).

τ = clip(PID(e, ė) + τ_ff, ±τ_max) [N·m], with the PID's anti-windup.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from server.control.pid import PidBank

FloatArray = NDArray[np.float64]


@dataclass(frozen=True)
class DriveGains:
    """Joint PID gains: wheel speed loops [N·m per rad/s, …] and steering angle loops [N·m/rad, …].

    The seed's starting points (wheel Kp 1e4, steering Kp 100) are for its units and masses;
    these are tuned for our model at a 25 Hz control rate (see PhysicsConfig).
    """

    drive_kp: float = 40.0
    drive_ki: float = 150.0
    drive_kd: float = 0.0
    steer_kp: float = 1500.0
    steer_ki: float = 100.0
    steer_kd: float = 60.0


@dataclass(frozen=True)
class ArmGains:
    """Arm joint PID gains per joint q1 … q6 [N·m/rad, N·m/(rad·s), N·m·s/rad].

    The seed's Kp 200, Ki 50, Kd 5–20 are a start; at the control rate each loop must keep
    Kd·dt/J < 2 for its joint's inertia J (armature included), so the light wrist joints get
    smaller gains than the shoulder and elbow.
    """

    kp: tuple[float, ...] = (400.0, 600.0, 300.0, 40.0, 40.0, 25.0)
    ki: tuple[float, ...] = (100.0, 150.0, 80.0, 20.0, 20.0, 10.0)
    kd: tuple[float, ...] = (40.0, 50.0, 30.0, 4.0, 4.0, 3.0)


class JointServo:
    """PID torques for every motor, with feed-forward and limits (see the module docstring)."""

    def __init__(
        self,
        kp: FloatArray,
        ki: FloatArray,
        kd: FloatArray,
        limits: FloatArray,
        dt: float,
    ) -> None:
        self.limits = np.asarray(limits, dtype=np.float64)
        self.pid = PidBank(kp, ki, kd, self.limits, dt, n=len(self.limits))

    def reset(self) -> None:
        """Forget every integrator."""
        self.pid.reset()

    def torques(
        self, error: FloatArray, error_rate: FloatArray, feedforward: FloatArray
    ) -> FloatArray:
        """Motor torques [N·m] for one control step."""
        tau: FloatArray = self.pid.step(error, error_rate)
        tau += feedforward
        np.clip(tau, -self.limits, self.limits, out=tau)
        return tau
