"""Tests of the bicycle model, Ackermann corner angles and wheel speeds."""

from __future__ import annotations

import math

import numpy as np
import pytest

from server.control.ackermann import (
    AckermannCommand,
    CornerAngles,
    WheelSpeeds,
    ackermann_command,
    bicycle_steering_angle,
    corner_steering_angles,
    limit_turn_radius,
    min_turn_radius,
    turn_radius,
    wheel_speeds,
)

L = 1.0
d = 0.88
R_w = 0.215
V_c = 0.03
L_d = 0.75
MAX_STEER = math.radians(60.0)

# Body-frame positions (x forward, y left) of the wheels, in each tuple's field order.
CORNER_POS = {"LF": (L, d), "RF": (L, -d), "LB": (-L, d), "RB": (-L, -d)}
WHEEL_POS = {
    "LF": (L, d),
    "LM": (0.0, d),
    "LB": (-L, d),
    "RF": (L, -d),
    "RM": (0.0, -d),
    "RB": (-L, -d),
}
STEER_OF_WHEEL = {"LF": "LF", "LB": "LB", "RF": "RF", "RB": "RB"}

RADII = [-1e4, -50.0, -7.0, -3.0, -1.5, -1.0, 1.0, 1.5, 3.0, 7.0, 50.0, 1e4]


def wheel_velocity(R: float, pos: tuple[float, float], v: float) -> tuple[float, float]:
    """Body-frame velocity [m/s] of a point rolling about the ICR (0, R) at yaw rate v / R."""
    omega = v / R
    x, y = pos
    return (-omega * (y - R), omega * x)


def test_hand_values_left_turn_R_3() -> None:
    corners = corner_steering_angles(3.0, L, d)
    assert math.degrees(corners.LF) == pytest.approx(25.26, abs=0.01)
    assert math.degrees(corners.RF) == pytest.approx(14.45, abs=0.01)
    assert corners.LB == -corners.LF
    assert corners.RB == -corners.RF

    w = wheel_speeds(V_c, 3.0, L, d, R_w)
    expected = WheelSpeeds(LF=0.109, LM=0.099, LB=0.109, RF=0.186, RM=0.181, RB=0.186)
    assert w == pytest.approx(expected, abs=1e-3)


def test_bicycle_and_turn_radius_formulas() -> None:
    alpha = 0.3
    delta = bicycle_steering_angle(alpha, L, L_d)
    assert delta == pytest.approx(math.atan(2 * L * math.sin(alpha) / L_d))
    assert turn_radius(delta, L) == pytest.approx(L / math.tan(delta))
    assert bicycle_steering_angle(-alpha, L, L_d) == -delta
    assert turn_radius(-delta, L) == pytest.approx(-L / math.tan(delta))


def test_turn_radius_straight_is_inf() -> None:
    assert turn_radius(0.0, L) == math.inf
    assert turn_radius(5e-7, L) == math.inf
    assert turn_radius(-5e-7, L) == math.inf
    assert math.isfinite(turn_radius(2e-6, L))
    assert turn_radius(0.01, L, straight_eps=0.1) == math.inf


def test_min_turn_radius() -> None:
    assert min_turn_radius(L, d, MAX_STEER) == pytest.approx(d + 1.0 / math.sqrt(3.0))
    for bad in (0.0, -0.1, math.pi / 2, 2.0):
        with pytest.raises(ValueError, match="max_steer"):
            min_turn_radius(L, d, bad)


def test_limit_turn_radius_keeps_sign() -> None:
    assert limit_turn_radius(0.5, 2.0) == 2.0
    assert limit_turn_radius(-0.5, 2.0) == -2.0
    assert limit_turn_radius(3.0, 2.0) == 3.0
    assert limit_turn_radius(-3.0, 2.0) == -3.0
    assert limit_turn_radius(math.inf, 2.0) == math.inf
    assert limit_turn_radius(-math.inf, 2.0) == -math.inf


@pytest.mark.parametrize("R", [r for r in RADII if r > 0])
def test_mirror_symmetry(R: float) -> None:
    left = corner_steering_angles(R, L, d)
    right = corner_steering_angles(-R, L, d)
    mirrored = CornerAngles(LF=-left.RF, RF=-left.LF, LB=-left.RB, RB=-left.LB)
    assert right == pytest.approx(mirrored, abs=1e-15)

    wl = wheel_speeds(V_c, R, L, d, R_w)
    wr = wheel_speeds(V_c, -R, L, d, R_w)
    for a, b in (("LF", "RF"), ("LM", "RM"), ("LB", "RB")):
        assert getattr(wr, a) == pytest.approx(getattr(wl, b), rel=1e-14)
        assert getattr(wr, b) == pytest.approx(getattr(wl, a), rel=1e-14)


@pytest.mark.parametrize("alpha", [0.01, 0.1, 0.3, 0.7, 1.2, 2.5])
def test_mirror_symmetry_of_whole_command(alpha: float) -> None:
    left = ackermann_command(alpha, V_c, L, d, R_w, L_d, MAX_STEER)
    right = ackermann_command(-alpha, V_c, L, d, R_w, L_d, MAX_STEER)
    assert (right.delta, right.R) == pytest.approx((-left.delta, -left.R))
    lc, lw = left.corners, left.wheels
    assert right.corners == pytest.approx(CornerAngles(-lc.RF, -lc.LF, -lc.RB, -lc.LB))
    assert right.wheels == pytest.approx(WheelSpeeds(lw.RF, lw.RM, lw.RB, lw.LF, lw.LM, lw.LB))


def test_right_turn_signs() -> None:
    c = corner_steering_angles(-3.0, L, d)
    # Inner (right) wheel steers more; both fronts steer clockwise (negative).
    assert c.RF < c.LF < 0.0
    assert c.RB > c.LB > 0.0
    w = wheel_speeds(V_c, -3.0, L, d, R_w)
    assert all(x > 0.0 for x in w)
    assert w.RM < w.LM
    assert w.RF < w.LF


@pytest.mark.parametrize("R", [1e9, -1e9])
def test_straight_limit(R: float) -> None:
    c = corner_steering_angles(R, L, d)
    assert max(abs(x) for x in c) < 1e-8
    w = wheel_speeds(V_c, R, L, d, R_w)
    assert np.allclose(w, V_c / R_w, rtol=1e-8, atol=0.0)


@pytest.mark.parametrize("R", [math.inf, -math.inf])
def test_straight_is_exact(R: float) -> None:
    assert corner_steering_angles(R, L, d) == CornerAngles(0.0, 0.0, 0.0, 0.0)
    assert wheel_speeds(V_c, R, L, d, R_w) == WheelSpeeds(*([V_c / R_w] * 6))


def test_alpha_zero_gives_exact_straight_command() -> None:
    cmd = ackermann_command(0.0, V_c, L, d, R_w, L_d, MAX_STEER)
    assert isinstance(cmd, AckermannCommand)
    assert cmd.delta == 0.0
    assert cmd[1] == math.inf  # R
    assert cmd.corners == CornerAngles(0.0, 0.0, 0.0, 0.0)
    assert cmd.wheels == WheelSpeeds(*([V_c / R_w] * 6))


def test_no_division_by_zero_near_wheel_row() -> None:
    for R in (d, -d, d + 1e-12, d - 1e-12, -d + 1e-12, 0.5 * d, -0.5 * d):
        c = corner_steering_angles(R, L, d)
        assert all(math.isfinite(x) and abs(x) <= math.pi / 2 for x in c)
    assert corner_steering_angles(d, L, d)[0] == pytest.approx(math.pi / 2)  # LF
    assert corner_steering_angles(-d, L, d)[1] == pytest.approx(math.pi / 2)  # RF
    with pytest.raises(ValueError, match="R must be non-zero"):
        wheel_speeds(V_c, 0.0, L, d, R_w)


@pytest.mark.parametrize("R", [*RADII, 0.5, -0.5, 0.2, -0.2])
def test_each_wheel_rolls_about_the_icr(R: float) -> None:
    """Kinematics: every wheel's ground velocity is along its heading at its commanded speed."""
    corners = corner_steering_angles(R, L, d)
    speeds = wheel_speeds(V_c, R, L, d, R_w)
    for name, pos in WHEEL_POS.items():
        heading = getattr(corners, STEER_OF_WHEEL[name]) if name in STEER_OF_WHEEL else 0.0
        vx, vy = wheel_velocity(R, pos, V_c)
        hx, hy = math.cos(heading), math.sin(heading)
        # No side slip: velocity perpendicular to the wheel axle ...
        assert vx * (-hy) + vy * hx == pytest.approx(0.0, abs=1e-12)
        # ... and rolling at the commanded speed along the heading.
        assert getattr(speeds, name) * R_w == pytest.approx(vx * hx + vy * hy, rel=1e-12)


@pytest.mark.parametrize("R", [1.5, 2.0, 3.0, 10.0, 100.0])
def test_corner_axles_point_at_icr(R: float) -> None:
    corners = corner_steering_angles(R, L, d)
    for name, (x, y) in CORNER_POS.items():
        delta = getattr(corners, name)
        # The axle line through (x, y) along (−sin δ, cos δ) passes through (0, R):
        # (ICR − p) is parallel to the axle, so its component along the heading vanishes.
        along_heading = (0.0 - x) * math.cos(delta) + (R - y) * math.sin(delta)
        assert along_heading == pytest.approx(0.0, abs=1e-12)
    assert corners.LF > corners.RF > 0.0  # inner wheel steers more


def test_steering_limits_over_all_alpha() -> None:
    R_min = min_turn_radius(L, d, MAX_STEER)
    for alpha in np.linspace(-math.pi, math.pi, 721):
        cmd = ackermann_command(float(alpha), V_c, L, d, R_w, L_d, MAX_STEER)
        radius = cmd.R
        assert all(abs(x) <= MAX_STEER for x in cmd.corners)
        assert abs(radius) >= R_min
        raw_radius = turn_radius(bicycle_steering_angle(float(alpha), L, L_d), L)
        if abs(raw_radius) < R_min:
            assert radius == math.copysign(R_min, raw_radius)
            inner = cmd.corners.LF if radius > 0 else cmd.corners.RF
            assert abs(inner) == pytest.approx(MAX_STEER, abs=1e-12)
        else:
            assert radius == raw_radius
        if math.isinf(radius):
            assert cmd.wheels == WheelSpeeds(*([V_c / R_w] * 6))
            continue
        assert cmd.delta == pytest.approx(math.atan(L / radius))
        # Speeds follow the commanded radius: ω·R_w = |V_c / R| · distance from the ICR.
        yaw_rate = abs(V_c / radius)
        for name, (x, y) in WHEEL_POS.items():
            dist = math.hypot(x, y - radius)
            assert getattr(cmd.wheels, name) * R_w == pytest.approx(yaw_rate * dist, rel=1e-12)


def test_tight_turn_is_limited() -> None:
    cmd = ackermann_command(1.0, V_c, L, d, R_w, L_d, MAX_STEER)
    R_min = min_turn_radius(L, d, MAX_STEER)
    radius, inner = cmd.R, cmd.corners.LF
    assert radius == R_min
    assert inner == pytest.approx(MAX_STEER)
    assert cmd.wheels == wheel_speeds(V_c, R_min, L, d, R_w)


def test_command_validates_geometry() -> None:
    with pytest.raises(ValueError, match="R_w"):
        ackermann_command(0.1, V_c, L, d, 0.0, L_d, MAX_STEER)
    with pytest.raises(ValueError, match="max_steer"):
        ackermann_command(0.1, V_c, L, d, R_w, L_d, 0.0)
