"""Tests of the vectorised PID bank."""

from __future__ import annotations

import numpy as np
import pytest

from server.control.pid import PidBank

DT = 0.01


class NaivePid:
    """Textbook PID with output clipping but no anti-windup (reference for the tests)."""

    def __init__(self, kp: float, ki: float, kd: float, u_limit: float, dt: float) -> None:
        self.kp, self.ki, self.kd, self.u_limit, self.dt = kp, ki, kd, u_limit, dt
        self.integral = 0.0

    def step(self, error: float, error_rate: float) -> float:
        self.integral += error * self.dt
        u = self.kp * error + self.ki * self.integral + self.kd * error_rate
        return float(np.clip(u, -self.u_limit, self.u_limit))


def simulate_plant(controller, setpoint: np.ndarray, steps: int, J: float = 1.0, b: float = 1.0):
    """Drive J·ω̇ = u − b·ω (explicit Euler) with a controller error → u; ω and u histories."""
    omega = np.zeros_like(setpoint)
    history = []
    u_history = []
    for _ in range(steps):
        error = setpoint - omega
        u = np.asarray(controller(error), dtype=float)
        omega = omega + DT * (u - b * omega) / J
        history.append(omega.copy())
        u_history.append(u.copy())
    return np.array(history), np.array(u_history)


def test_first_order_plant_converges() -> None:
    setpoint = np.array([1.0, -2.0, 0.5])
    pid = PidBank(kp=5.0, ki=10.0, kd=0.0, u_limit=50.0, dt=DT, n=3)
    history, u = simulate_plant(lambda e: pid.step(e), setpoint, 2000)
    np.testing.assert_allclose(history[-1], setpoint, atol=1e-4)
    # The steady-state effort b·ω is carried by the integral term.
    np.testing.assert_allclose(u[-1], setpoint, atol=1e-3)
    np.testing.assert_allclose(pid.integral * 10.0, setpoint, atol=1e-3)


def test_output_respects_limits() -> None:
    limits = np.array([1.0, 2.0, 5.0])
    pid = PidBank(kp=[10.0, 20.0, 30.0], ki=[5.0, 5.0, 5.0], kd=0.1, u_limit=limits, dt=DT)
    rng = np.random.default_rng(0)
    for _ in range(500):
        u = pid.step(rng.normal(0.0, 3.0, 3))
        assert u.shape == (3,)
        assert np.all(np.abs(u) <= limits)
    assert np.all(np.abs(pid.integral * 5.0) <= limits)


def test_anti_windup_reduces_overshoot() -> None:
    """A long saturated rise: conditional integration overshoots far less than a naive PID."""
    kp, ki, limit = 2.0, 4.0, 2.0
    setpoint = np.array([1.8])  # needs u = 1.8 of the 2.0 available: a slow, saturated rise
    pid = PidBank(kp, ki, 0.0, limit, DT, n=1)
    naive = NaivePid(kp, ki, 0.0, limit, DT)
    ours, u_ours = simulate_plant(lambda e: pid.step(e), setpoint, 3000)
    theirs, _ = simulate_plant(lambda e: np.array([naive.step(float(e[0]), 0.0)]), setpoint, 3000)
    assert np.any(np.abs(u_ours) >= limit)  # the test really saturates
    overshoot_ours = ours.max() - setpoint[0]
    overshoot_naive = theirs.max() - setpoint[0]
    assert overshoot_naive > 0.1
    assert overshoot_ours < 0.5 * overshoot_naive
    assert ours[-1, 0] == pytest.approx(setpoint[0], abs=1e-3)


def test_integral_frozen_while_saturated_and_pushing() -> None:
    pid = PidBank(kp=100.0, ki=1.0, kd=0.0, u_limit=10.0, dt=DT)
    for _ in range(100):
        u = pid.step(1.0)  # kp·e alone saturates
        assert u[0] == 10.0
    assert pid.integral[0] == 0.0
    # Once the output leaves saturation, integration resumes.
    assert pid.step(-0.05)[0] == pytest.approx(-5.0 - 0.05 * DT)
    assert pid.integral[0] == pytest.approx(-0.05 * DT)
    # Saturated the other way with the error pushing further: frozen again.
    pid.step(-1.0)
    assert pid.integral[0] == pytest.approx(-0.05 * DT)


def test_integral_clamp() -> None:
    pid = PidBank(kp=0.0, ki=2.0, kd=0.0, u_limit=3.0, dt=DT)
    for _ in range(1000):
        pid.step(4.7)  # steps of ki·e·dt = 0.094 do not land on the limit
        # ki·I never exceeds u_limit.
        assert pid.integral[0] * 2.0 <= 3.0 + 1e-12
    assert pid.integral_output[0] == pytest.approx(3.0, abs=1e-12)
    assert pid.integral[0] == pytest.approx(1.5, abs=1e-12)
    for _ in range(1000):
        pid.step(-4.7)
    assert pid.integral_output[0] == pytest.approx(-3.0, abs=1e-12)


def test_derivative_from_error_rate() -> None:
    pid = PidBank(kp=0.0, ki=0.0, kd=[2.0, 3.0], u_limit=100.0, dt=DT)
    u = pid.step([10.0, -10.0], error_rate=[1.5, -2.0])
    np.testing.assert_allclose(u, [3.0, -6.0])
    # The given rate is used as is, whatever the error did.
    u = pid.step([-50.0, 50.0], error_rate=[0.5, 0.5])
    np.testing.assert_allclose(u, [1.0, 1.5])


def test_derivative_from_difference_no_first_kick() -> None:
    pid = PidBank(kp=0.0, ki=0.0, kd=1.0, u_limit=1e6, dt=DT)
    assert pid.step(5.0)[0] == 0.0  # no derivative kick on the first call
    assert pid.step(5.1)[0] == pytest.approx(0.1 / DT)
    assert pid.step(5.1)[0] == pytest.approx(0.0)
    pid.reset()
    assert pid.step(-3.0)[0] == 0.0


def test_derivative_filter() -> None:
    tau = 0.05
    pid = PidBank(kp=0.0, ki=0.0, kd=1.0, u_limit=1e6, dt=DT, d_filter_tau_s=tau)
    beta = 1.0 - np.exp(-DT / tau)
    pid.step(0.0)
    rates = [pid.step(0.01 * (k + 1))[0] for k in range(200)]  # a ramp of slope 1 /s
    assert rates[0] == pytest.approx(beta * 1.0)
    assert rates[1] == pytest.approx(beta + (1 - beta) * beta)
    assert rates[-1] == pytest.approx(1.0, rel=1e-6)


def test_gain_shapes_and_inference() -> None:
    assert PidBank(1.0, 0.0, 0.0, 1.0, DT).n == 1
    assert PidBank(np.ones(4), 0.0, 0.0, 1.0, DT).n == 4
    assert PidBank(1.0, 0.0, 0.0, 1.0, DT, n=7).step(np.zeros(7)).shape == (7,)
    assert PidBank(1.0, 0.0, 0.0, 1.0, DT, n=3).step(2.0).shape == (3,)


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"kp": -1.0}, "kp"),
        ({"ki": np.nan}, "ki"),
        ({"kd": [1.0, -1.0]}, "kd"),
        ({"u_limit": np.inf}, "u_limit"),
        ({"dt": 0.0}, "dt"),
        ({"d_filter_tau_s": -0.1}, "d_filter_tau_s"),
        ({"kp": [1.0, 2.0], "ki": [1.0, 2.0, 3.0]}, "disagree"),
        ({"kp": np.ones((2, 2))}, "1-D"),
        ({"kp": [1.0, 2.0], "n": 3}, r"shape \(3,\)"),
    ],
)
def test_invalid_parameters(kwargs: dict[str, object], match: str) -> None:
    params: dict[str, object] = {"kp": 1.0, "ki": 1.0, "kd": 0.0, "u_limit": 1.0, "dt": DT}
    params.update(kwargs)
    with pytest.raises(ValueError, match=match):
        PidBank(**params)  # type: ignore[arg-type]


def test_step_rejects_wrong_shape() -> None:
    pid = PidBank(np.ones(3), 0.0, 0.0, 1.0, DT)
    with pytest.raises(ValueError, match="error"):
        pid.step(np.zeros(4))


def test_returned_array_is_not_reused() -> None:
    pid = PidBank(1.0, 0.0, 0.0, 10.0, DT, n=2)
    first = pid.step([1.0, 2.0])
    pid.step([3.0, 4.0])
    np.testing.assert_array_equal(first, [1.0, 2.0])
    integral = pid.integral
    integral[:] = 99.0
    assert np.all(pid.integral != 99.0)
