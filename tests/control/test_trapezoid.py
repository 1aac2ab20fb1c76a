"""Tests of the synchronised joint-space trapezoid."""

from __future__ import annotations

import math

import numpy as np
import pytest

from server.control.trapezoid import JointTrapezoid, plan_synchronized_trapezoid

Q0 = np.array([0.0, 1.0, -0.5, 2.0])
Q1 = np.array([1.5, 0.2, -0.5, 3.0])
V_MAX = np.array([0.5, 0.4, 0.3, 1.0])
A_MAX = np.array([1.0, 0.5, 0.2, 2.0])


def dense(plan: JointTrapezoid, n: int = 4001) -> tuple[np.ndarray, ...]:
    """Positions, velocities and accelerations sampled over [0, T], each shape (n, joints)."""
    samples = [plan.sample(float(t)) for t in np.linspace(0.0, plan.duration_s, n)]
    return tuple(np.array([s[i] for s in samples]) for i in range(3))


def test_endpoints_exact_and_at_rest() -> None:
    plan = plan_synchronized_trapezoid(Q0, Q1, V_MAX, A_MAX)
    for t, q_expected in ((0.0, Q0), (-1.0, Q0), (plan.duration_s, Q1), (plan.duration_s + 5, Q1)):
        q, qd, qdd = plan.sample(t)
        np.testing.assert_array_equal(q, q_expected)
        np.testing.assert_array_equal(qd, 0.0)
        np.testing.assert_array_equal(qdd, 0.0)


def test_limits_respected_and_binding() -> None:
    plan = plan_synchronized_trapezoid(Q0, Q1, V_MAX, A_MAX)
    _, qd, qdd = dense(plan)
    assert np.all(np.abs(qd) <= V_MAX * (1 + 1e-9))
    assert np.all(np.abs(qdd) <= A_MAX * (1 + 1e-9))
    # Minimal time: some joint reaches its velocity or acceleration limit.
    assert np.any(np.isclose(np.abs(qd).max(axis=0), V_MAX, rtol=1e-6)) or np.any(
        np.isclose(np.abs(qdd).max(axis=0), A_MAX, rtol=1e-6)
    )


def test_joints_move_together() -> None:
    plan = plan_synchronized_trapezoid(Q0, Q1, V_MAX, A_MAX)
    q, _, _ = dense(plan)
    delta = Q1 - Q0
    moving = delta != 0.0
    progress = (q[:, moving] - Q0[moving]) / delta[moving]
    # One common normalised profile: every moving joint has the same progress at every instant.
    np.testing.assert_allclose(progress, progress[:, :1].repeat(progress.shape[1], 1), atol=1e-12)
    assert np.all(np.diff(progress[:, 0]) >= -1e-12)
    # The joint that does not move stays put.
    assert np.all(q[:, ~moving] == Q0[~moving])
    # All arrive together at T, and not before.
    q_before, _, _ = plan.sample(0.99 * plan.duration_s)
    assert np.all(np.abs(q_before - Q1)[moving] > 0.0)


def test_trapezoid_timing_by_hand() -> None:
    # One joint: 2 rad at 1 rad/s, 1 rad/s²: 1 s up, 1 s cruise, 1 s down.
    plan = plan_synchronized_trapezoid([0.0], [2.0], 1.0, 1.0)
    assert plan.duration_s == pytest.approx(3.0)
    assert plan.accel_time_s == pytest.approx(1.0)
    q, qd, qdd = plan.sample(0.5)
    assert (q[0], qd[0], qdd[0]) == pytest.approx((0.125, 0.5, 1.0))
    q, qd, qdd = plan.sample(1.5)
    assert (q[0], qd[0], qdd[0]) == pytest.approx((1.0, 1.0, 0.0))
    q, qd, qdd = plan.sample(2.5)
    assert (q[0], qd[0], qdd[0]) == pytest.approx((1.875, 0.5, -1.0))


def test_triangle_when_short() -> None:
    # 0.5 rad at 1 rad/s², 1 rad/s: the cruise speed is never reached.
    plan = plan_synchronized_trapezoid([0.0, 0.0], [0.5, -0.25], 1.0, 1.0)
    t_half = math.sqrt(0.5)
    assert plan.accel_time_s == pytest.approx(t_half)
    assert plan.duration_s == pytest.approx(2.0 * t_half)
    _, qd, _ = dense(plan)
    assert np.abs(qd[:, 0]).max() == pytest.approx(t_half, rel=1e-3)
    assert np.abs(qd[:, 0]).max() < 1.0
    q_mid, _, _ = plan.sample(t_half)
    np.testing.assert_allclose(q_mid, [0.25, -0.125])


def test_min_duration_stretches_the_profile() -> None:
    fast = plan_synchronized_trapezoid(Q0, Q1, V_MAX, A_MAX)
    plan = plan_synchronized_trapezoid(Q0, Q1, V_MAX, A_MAX, min_duration_s=3 * fast.duration_s)
    assert plan.duration_s == pytest.approx(3 * fast.duration_s)
    assert plan.accel_time_s / plan.duration_s == pytest.approx(fast.accel_time_s / fast.duration_s)
    _, qd, qdd = dense(plan)
    assert np.all(np.abs(qd) <= V_MAX / 3 * (1 + 1e-9))
    assert np.all(np.abs(qdd) <= A_MAX / 9 * (1 + 1e-9))
    np.testing.assert_array_equal(plan.sample(plan.duration_s)[0], Q1)
    # A shorter min_duration than needed changes nothing.
    assert plan_synchronized_trapezoid(Q0, Q1, V_MAX, A_MAX, 0.1).duration_s == fast.duration_s


@pytest.mark.parametrize("min_duration", [0.0, 2.5])
def test_zero_motion_holds(min_duration: float) -> None:
    plan = plan_synchronized_trapezoid(Q0, Q0, V_MAX, A_MAX, min_duration_s=min_duration)
    assert plan.duration_s == min_duration
    assert plan.accel_time_s == 0.0
    for t in (-1.0, 0.0, 1.0, 5.0):
        q, qd, qdd = plan.sample(t)
        np.testing.assert_array_equal(q, Q0)
        np.testing.assert_array_equal(qd, 0.0)
        np.testing.assert_array_equal(qdd, 0.0)


def test_scalar_limits_broadcast() -> None:
    plan = plan_synchronized_trapezoid(Q0, Q1, 0.5, 1.0)
    _, qd, qdd = dense(plan)
    assert np.abs(qd).max() == pytest.approx(0.5, rel=1e-6)
    assert np.abs(qdd).max() <= 1.0 * (1 + 1e-9)


def test_plan_is_immutable() -> None:
    q0 = Q0.copy()
    plan = plan_synchronized_trapezoid(q0, Q1, V_MAX, A_MAX)
    q0[0] = 42.0
    assert plan.q0[0] == Q0[0]
    with pytest.raises(ValueError):
        plan.q1[0] = 1.0
    with pytest.raises(AttributeError):
        plan.duration_s = 1.0  # type: ignore[misc]


@pytest.mark.parametrize(
    ("args", "match"),
    [
        ((Q0, Q1[:2], V_MAX, A_MAX), "shape"),
        ((Q0, Q1, 0.0, A_MAX), "v_max"),
        ((Q0, Q1, V_MAX, -1.0), "a_max"),
        ((Q0, Q1, V_MAX[:2], A_MAX), "v_max"),
        ((Q0, Q1 * np.nan, V_MAX, A_MAX), "finite"),
        ((Q0, Q1, V_MAX, A_MAX, -1.0), "min_duration_s"),
    ],
)
def test_invalid(args: tuple[object, ...], match: str) -> None:
    with pytest.raises(ValueError, match=match):
        plan_synchronized_trapezoid(*args)  # type: ignore[arg-type]
