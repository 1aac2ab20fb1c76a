"""The rover's drive controller: path → steering angles and wheel speeds → joint torques.

One step, in the seed's order: pure pursuit gives α; α and the chassis speed pass the 0.25 s
command filters; the bicycle model and Ackermann geometry give the corner angles and the six
wheel speeds; one PID per joint (steering: angle loop, wheels: speed loop) gives torques.
Pure numpy: it sees numbers, never MuJoCo.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import NamedTuple

import numpy as np
from numpy.typing import NDArray

from server.control.ackermann import ackermann_command
from server.control.lag_filter import FirstOrderLag
from server.control.pid import PidBank
from server.control.pure_pursuit import PurePursuit, PursuitOutput
from server.control.speed_profile import SpeedProfile, SpeedProfileConfig

N_WHEELS = 6
N_CORNERS = 4


@dataclass(frozen=True)
class DriveGains:
    """Joint PID gains: wheel speed loops [N·m per rad/s, …] and steering angle loops [N·m/rad, …].

    The seed's starting points (wheel Kp 1e4, steering Kp 100) are for its units and masses;
    these are tuned for our model at a 50 Hz control rate.
    """

    drive_kp: float = 40.0
    drive_ki: float = 150.0
    drive_kd: float = 0.0
    steer_kp: float = 1500.0
    steer_ki: float = 100.0
    steer_kd: float = 60.0


@dataclass(frozen=True)
class DriveConfig:
    """Everything the drive controller needs [SI, rad]; geometry uses the seed's names."""

    L: float
    d: float
    R_w: float
    max_steer_rad: float
    lookahead_m: float = 0.75
    alpha_filter_tau_s: float = 0.25
    speed_filter_tau_s: float = 0.25
    speed_profile: SpeedProfileConfig = field(default_factory=SpeedProfileConfig)
    gains: DriveGains = field(default_factory=DriveGains)
    drive_torque_limit_nm: float = 500.0
    steer_torque_limit_nm: float = 500.0
    stop_speed_mps: float = 0.05
    """The seed's "at goal" speed: slower than this counts as stopped [m/s]."""


class DriveOutput(NamedTuple):
    """One control step's commands and the quantities behind them."""

    v_cmd: float
    """Filtered chassis speed command V_c [m/s]."""
    alpha: float
    """Filtered target direction angle α [rad]."""
    curvature: float
    """Commanded 1/R [1/m] (0 when straight)."""
    steer_cmd: NDArray[np.float64]
    omega_cmd: NDArray[np.float64]
    tau: NDArray[np.float64]
    """Joint torques [N·m]: the six drive motors (wheel order), then the four steering motors."""
    pursuit: PursuitOutput
    arrived: bool
    """The profile has brought the rover to the end of the path and it has stopped."""


class DriveController:
    """Pure pursuit + Ackermann + joint PIDs for one path; see the module docstring."""

    def __init__(self, config: DriveConfig, waypoints: NDArray[np.float64], dt: float) -> None:
        self.config = config
        self.dt = dt
        self.pursuit = PurePursuit(waypoints, config.lookahead_m)
        self.profile = SpeedProfile(config.speed_profile, dt)
        self.alpha_filter = FirstOrderLag(config.alpha_filter_tau_s, dt)
        self.speed_filter = FirstOrderLag(config.speed_filter_tau_s, dt)
        g = config.gains
        n = N_WHEELS + N_CORNERS
        kp = np.r_[np.full(N_WHEELS, g.drive_kp), np.full(N_CORNERS, g.steer_kp)]
        ki = np.r_[np.full(N_WHEELS, g.drive_ki), np.full(N_CORNERS, g.steer_ki)]
        kd = np.r_[np.full(N_WHEELS, g.drive_kd), np.full(N_CORNERS, g.steer_kd)]
        limit = np.r_[
            np.full(N_WHEELS, config.drive_torque_limit_nm),
            np.full(N_CORNERS, config.steer_torque_limit_nm),
        ]
        self.pid = PidBank(kp, ki, kd, limit, dt, n=n)
        self._error = np.zeros(n)
        self._rate = np.zeros(n)
        self._steer_cmd = np.zeros(N_CORNERS)
        self._omega_cmd = np.zeros(N_WHEELS)

    def set_path(self, waypoints: NDArray[np.float64]) -> None:
        """Follow a new path from where the rover is (controller filters keep their state)."""
        self.pursuit = PurePursuit(waypoints, self.config.lookahead_m)

    def reset(self) -> None:
        """Back to rest: profile, filters, PIDs and the path search start over."""
        self.pursuit.reset()
        self.profile.reset()
        self.alpha_filter.reset()
        self.speed_filter.reset()
        self.pid.reset()

    def step(
        self,
        t: float,
        pose: tuple[float, float, float],
        v: float,
        steer: NDArray[np.float64],
        steer_rate: NDArray[np.float64],
        omega: NDArray[np.float64],
        v_set: float,
    ) -> DriveOutput:
        """One control step.

        Args:
            t: mission time [s] (the profile starts after its delay).
            pose: x, y [m] and yaw [rad] of the chassis.
            v: measured chassis speed [m/s].
            steer, steer_rate: corner angles [rad] and rates [rad/s], corner order.
            omega: wheel speeds [rad/s], wheel order.
            v_set: requested cruise speed [m/s]; 0 brings the rover to a stop.
        """
        c = self.config
        pp = self.pursuit.step(*pose)
        v_prof = self.profile.step(t, v_set, pp.remaining_m)
        V_c = self.speed_filter.step(v_prof)
        alpha = self.alpha_filter.step(pp.alpha)
        cmd = ackermann_command(alpha, V_c, c.L, c.d, c.R_w, c.lookahead_m, c.max_steer_rad)
        self._steer_cmd[:] = cmd.corners
        self._omega_cmd[:] = cmd.wheels
        tau = self._torques(steer, steer_rate, omega)
        arrived = pp.remaining_m <= 0.0 and v_prof == 0.0 and abs(v) < c.stop_speed_mps
        curvature = 0.0 if math.isinf(cmd.R) else 1.0 / cmd.R
        return DriveOutput(
            V_c,
            alpha,
            curvature,
            self._steer_cmd.copy(),
            self._omega_cmd.copy(),
            tau,
            pp,
            arrived,
        )

    def hold(
        self,
        steer: NDArray[np.float64],
        steer_rate: NDArray[np.float64],
        omega: NDArray[np.float64],
    ) -> NDArray[np.float64]:
        """Brake: wheel speeds to 0 and steering held at the last command; returns torques.

        The torques are in ``DriveOutput.tau`` order: drive motors, then steering motors.
        """
        self._omega_cmd[:] = 0.0
        return self._torques(steer, steer_rate, omega)

    @property
    def steer_cmd(self) -> NDArray[np.float64]:
        """The last corner-angle command [rad] (a copy)."""
        return self._steer_cmd.copy()

    @property
    def omega_cmd(self) -> NDArray[np.float64]:
        """The last wheel-speed command [rad/s] (a copy)."""
        return self._omega_cmd.copy()

    def _torques(
        self,
        steer: NDArray[np.float64],
        steer_rate: NDArray[np.float64],
        omega: NDArray[np.float64],
    ) -> NDArray[np.float64]:
        """PID torques [N·m]: wheels on speed error, corners on angle error with −rate as D."""
        e, r = self._error, self._rate
        np.subtract(self._omega_cmd, omega, out=e[:N_WHEELS])
        np.subtract(self._steer_cmd, steer, out=e[N_WHEELS:])
        np.negative(steer_rate, out=r[N_WHEELS:])
        return self.pid.step(e, r)
