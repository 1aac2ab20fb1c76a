"""Ackermann steering of the six-wheel rover: bicycle model, corner angles and wheel speeds.

Geometry (body frame, x forward, y left): the middle wheels sit at (0, ±d), the corner wheels at
(±L, ±d). The instantaneous centre of rotation (ICR) lies on the middle axle at (0, R); R > 0 is a
left turn and straight driving is R = ±∞ (``math.inf``).
"""

from __future__ import annotations

import math
from typing import NamedTuple


class CornerAngles(NamedTuple):
    """Steering angles of the four corner wheels [rad], positive counter-clockwise."""

    LF: float
    RF: float
    LB: float
    RB: float


class WheelSpeeds(NamedTuple):
    """Angular speeds of the six wheels [rad/s], positive when driving the rover forward."""

    LF: float
    LM: float
    LB: float
    RF: float
    RM: float
    RB: float


class AckermannCommand(NamedTuple):
    """One steering and drive command.

    ``delta`` is the bicycle steering angle of the commanded radius, ``atan(L / R)`` [rad] (0 when
    straight); ``R`` is the turn radius actually commanded, after limiting [m].
    """

    delta: float
    R: float
    corners: CornerAngles
    wheels: WheelSpeeds


_STRAIGHT_CORNERS = CornerAngles(0.0, 0.0, 0.0, 0.0)


def bicycle_steering_angle(alpha: float, L: float, L_d: float) -> float:
    """Pure-pursuit bicycle steering angle δ = atan(2·L·sin(α) / L_d) [rad].

    Args:
        alpha: target direction angle α [rad], positive = look-ahead point to the left.
        L: bicycle length [m].
        L_d: look-ahead distance [m], > 0.
    """
    return math.atan(2.0 * L * math.sin(alpha) / L_d)


def turn_radius(delta: float, L: float, straight_eps: float = 1e-6) -> float:
    """Turn radius of the rover centre R = L / tan(δ) [m]; ``math.inf`` when |δ| < eps [rad]."""
    if abs(delta) < straight_eps:
        return math.inf
    return L / math.tan(delta)


def min_turn_radius(L: float, d: float, max_steer: float) -> float:
    """Smallest |R| at which the inner corner wheel reaches the limit: d + L / tan(max_steer) [m].

    Args:
        L: bicycle length [m].
        d: half track width [m].
        max_steer: steering joint limit [rad], in (0, π/2).
    """
    if not 0.0 < max_steer < 0.5 * math.pi:
        raise ValueError(f"max_steer must be in (0, pi/2) rad, got {max_steer}")
    return d + L / math.tan(max_steer)


def limit_turn_radius(R: float, R_min: float) -> float:
    """Clamp the turn radius to |R| >= R_min keeping its sign [m]; ±∞ (straight) is unchanged."""
    if abs(R) < R_min:
        return math.copysign(R_min, R)
    return R


def _atan_ratio(num: float, den: float) -> float:
    """atan(num / den) in [−π/2, π/2] [rad] without dividing; den = ±0 gives ±π/2 (num > 0)."""
    return math.atan2(math.copysign(num, den), abs(den))


def corner_steering_angles(R: float, L: float, d: float) -> CornerAngles:
    """Corner-wheel steering angles for turn radius R [rad].

    δ_LF = atan(L / (R − d)), δ_RF = atan(L / (R + d)), δ_LB = −δ_LF, δ_RB = −δ_RF; straight
    (R = ±∞) gives zeros. Each angle lies in [−π/2, π/2] and is computed without division, so
    |R| = d (the ICR on a wheel row) gives ±π/2 instead of failing.

    Args:
        R: turn radius of the rover centre [m], > 0 = left.
        L: bicycle length [m], > 0.
        d: half track width [m].
    """
    if math.isinf(R):
        return _STRAIGHT_CORNERS
    lf = _atan_ratio(L, R - d)
    rf = _atan_ratio(L, R + d)
    return CornerAngles(lf, rf, -lf, -rf)


def wheel_speeds(V_c: float, R: float, L: float, d: float, R_w: float) -> WheelSpeeds:
    """Wheel angular speeds for chassis speed V_c on turn radius R [rad/s].

    ω_LM = (V_c/R_w)·(R − d)/R, ω_RM = (V_c/R_w)·(R + d)/R,
    ω_LF = ω_LB = (V_c/R_w)·sqrt(L² + (R − d)²)/|R|,
    ω_RF = ω_RB = (V_c/R_w)·sqrt(L² + (R + d)²)/|R|;
    straight (R = ±∞): all V_c/R_w.

    The corner formulas hold for |R| > d (always true after ``limit_turn_radius``). For |R| < d
    the ICR lies between the centre and a wheel row; the inner corner wheels, steered by
    ``corner_steering_angles`` to point forward, then roll backwards, so their speed takes the
    sign of (R ∓ d)·R. This is the same rule ω = Ω × (distance from the ICR) / R_w along each
    wheel's heading, with yaw rate Ω = V_c / R [rad/s].

    Args:
        V_c: chassis centre speed [m/s].
        R: turn radius [m], non-zero.
        L: bicycle length [m].
        d: half track width [m].
        R_w: wheel radius [m], > 0.
    """
    w = V_c / R_w
    if math.isinf(R):
        return WheelSpeeds(w, w, w, w, w, w)
    if R == 0.0:
        raise ValueError("R must be non-zero (turning on the spot has no finite chassis speed)")
    inner = R - d
    outer = R + d
    left_mid = w * inner / R
    right_mid = w * outer / R
    left_corner = w * math.hypot(L, inner) / abs(R)
    right_corner = w * math.hypot(L, outer) / abs(R)
    # Inner corner wheels roll backwards when the ICR lies between them and the centre.
    if (inner < 0.0) != (R < 0.0):
        left_corner = -left_corner
    if (outer < 0.0) != (R < 0.0):
        right_corner = -right_corner
    return WheelSpeeds(left_corner, left_mid, left_corner, right_corner, right_mid, right_corner)


def _clamp(value: float, limit: float) -> float:
    """Clamp ``value`` to [−limit, limit]."""
    return limit if value > limit else -limit if value < -limit else value


def ackermann_command(
    alpha: float,
    V_c: float,
    L: float,
    d: float,
    R_w: float,
    L_d: float,
    max_steer: float,
) -> AckermannCommand:
    """The whole chain from the pure-pursuit angle α to corner angles and wheel speeds.

    δ = atan(2·L·sin α / L_d) → R = L / tan δ → |R| >= R_min = d + L / tan(max_steer) (sign kept)
    → corner angles (clamped to ±max_steer [rad]) and wheel speeds [rad/s] for the commanded R.

    Args:
        alpha: target direction angle α [rad], > 0 = left.
        V_c: chassis centre speed [m/s].
        L: bicycle length [m], > 0.
        d: half track width [m], >= 0.
        R_w: wheel radius [m], > 0.
        L_d: look-ahead distance [m], > 0.
        max_steer: corner steering limit [rad], in (0, π/2).
    """
    if not (L > 0.0 and d >= 0.0 and R_w > 0.0 and L_d > 0.0):
        raise ValueError(f"need L > 0, d >= 0, R_w > 0, L_d > 0; got {L=}, {d=}, {R_w=}, {L_d=}")
    R = limit_turn_radius(
        turn_radius(bicycle_steering_angle(alpha, L, L_d), L), min_turn_radius(L, d, max_steer)
    )
    if math.isinf(R):
        return AckermannCommand(0.0, R, _STRAIGHT_CORNERS, wheel_speeds(V_c, R, L, d, R_w))
    c = corner_steering_angles(R, L, d)
    corners = CornerAngles(
        _clamp(c.LF, max_steer),
        _clamp(c.RF, max_steer),
        _clamp(c.LB, max_steer),
        _clamp(c.RB, max_steer),
    )
    return AckermannCommand(math.atan(L / R), R, corners, wheel_speeds(V_c, R, L, d, R_w))
