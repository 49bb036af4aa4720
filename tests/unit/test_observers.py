"""Disturbance observers: the exact held-input update, convergence on known disturbances,
the frequency response of the design, and second-order accuracy against continuous time."""

import math

import numpy as np
import pytest
import scipy.linalg
from scipy.integrate import solve_ivp

from prescribed.control.disturbance_observers import (
    OBSERVER_MEMORY,
    ObserverKind,
    eso_gains,
    eso_transition,
    estimate,
    record,
    transfer,
)

IDENTITY = np.eye(3)  # J = I: ω × Jω = 0, so u is the torque itself
ESO, NDO = 0, 1


@pytest.mark.parametrize("order", [2, 3, 4])
@pytest.mark.parametrize("a_dt", [1e-6, 1e-3, 0.1, 0.99, 1.01, 5.0])
def test_update_is_the_matrix_exponential_of_the_error_dynamics(order, a_dt):
    dt = 1e-3
    a = a_dt / dt
    phi, psi, xi = eso_transition(order, a, dt)
    m = np.diag(np.ones(order - 1), 1)
    m[:, 0] -= eso_gains(order, a)
    aug = np.zeros((3 * order, 3 * order))  # Van Loan: blocks of e^{MΔ}, ∫e^{Mr}dr, ∫∫
    aug[:order, :order] = m * dt
    aug[:order, order : 2 * order] = np.eye(order) * dt
    aug[order : 2 * order, 2 * order :] = np.eye(order) * dt
    exact = scipy.linalg.expm(aug)
    assert np.allclose(phi, exact[:order, :order], rtol=1e-10, atol=1e-14)
    assert np.allclose(psi, exact[:order, order : 2 * order], rtol=1e-10, atol=1e-14 * dt)
    # ∫₀^Δ e^{Mr} r dr = Δ ∫₀^Δ e^{Mr} dr − ∫₀^Δ ∫₀^r e^{Ms} ds dr
    xi_exact = dt * exact[:order, order : 2 * order] - exact[:order, 2 * order :]
    assert np.allclose(xi, xi_exact, rtol=1e-8, atol=1e-14 * dt * dt)


@pytest.mark.parametrize("order", [2, 3, 4])
def test_every_error_pole_is_at_minus_the_bandwidth(order):
    a = 37.0
    m = np.diag(np.ones(order - 1), 1)
    m[:, 0] -= eso_gains(order, a)
    coefficients = np.poly(m)
    assert np.allclose(coefficients, np.poly(np.full(order, -a)), rtol=1e-12)


def _run(kind, order, a, dt, steps, disturbance, torque=lambda k: 0.0, axis=0):
    """The observer on the exact samples of ḣ = τ + f (J = I, τ held), returns (t, f, f̂)."""
    memory = np.zeros(OBSERVER_MEMORY)
    h = np.zeros(3)
    x = np.zeros(6)
    tau = np.zeros(3)
    out = []
    for k in range(steps):
        t = k * dt
        x[3:] = h
        f_hat = estimate(t, x, kind, order, a, 0.0, IDENTITY, memory)
        out.append((t, disturbance.value(t), f_hat[axis]))
        tau[:] = torque(k)
        record(t, x, tau, IDENTITY, memory)
        h = h + tau * dt + disturbance.integral(t, t + dt)
    return np.array(out).T


class Constant:
    def __init__(self, c):
        self.c = c

    def value(self, t):
        return self.c

    def integral(self, t0, t1):
        return np.full(3, self.c * (t1 - t0))


class Sine:
    def __init__(self, amplitude, w):
        self.amplitude, self.w = amplitude, w

    def value(self, t):
        return self.amplitude * math.sin(self.w * t)

    def integral(self, t0, t1):
        return np.full(3, self.amplitude * (math.cos(self.w * t0) - math.cos(self.w * t1)) / self.w)


@pytest.mark.parametrize("kind,order", [(ESO, 2), (ESO, 3), (ESO, 4), (NDO, 1)])
def test_a_constant_disturbance_is_found_at_the_designed_rate(kind, order):
    a, dt = 50.0, 1e-3
    t, f, f_hat = _run(kind, order, a, dt, 1200, Constant(0.5), torque=lambda k: 0.1 * math.sin(k))
    error = np.abs(f - f_hat)
    assert error[t >= 1.0].max() < 1e-12  # exact in steady state: no bias
    # |f̃| ~ t^(n−1) e^(−at) (n poles at −a): over [0.2, 0.4] s the decay rate is a within the
    # polynomial factor
    window = (t > 0.2) & (t < 0.4) & (error > 1e-14)
    slope = np.polyfit(
        t[window], np.log(error[window]) - (max(order, 1) - 1) * np.log(t[window]), 1
    )[0]
    assert slope == pytest.approx(-a, rel=0.05)


@pytest.mark.parametrize("kind,order", [(ESO, 2), (ESO, 3), (ESO, 4), (NDO, 1)])
def test_a_sinusoid_is_followed_as_the_designed_transfer_function_says(kind, order):
    a, w, dt = 40.0, 3.0, 2e-4
    period = 2 * math.pi / w
    t, _, f_hat = _run(kind, order, a, dt, int(6 * period / dt), Sine(0.5, w))
    late = t > 3 * period
    basis = np.column_stack([np.sin(w * t[late]), np.cos(w * t[late])])
    s, c = np.linalg.lstsq(basis, f_hat[late], rcond=None)[0]
    measured = (s + 1j * c) / 0.5  # response to sin(wt), as a complex gain
    design = transfer(ObserverKind.NDO if kind == NDO else ObserverKind.ESO, order, a, w)
    # an ESO of order ≥ 3 returns f̂ + (Δ/2) f̂′: the mean over the coming hold period
    lead = dt / 2 if kind == ESO and order >= 3 else 0.0
    expected = design * (1 + 1j * w * lead)
    assert abs(measured - expected) < 2e-4 * abs(expected)
    target = 0.5 * np.sin(w * (t[late] + lead))
    residual = np.abs(target - f_hat[late]).max()
    assert residual == pytest.approx(0.5 * abs(np.exp(1j * w * lead) - expected), rel=0.02)


@pytest.mark.parametrize("order", [2, 3])
def test_the_sampled_observer_converges_to_its_continuous_design_at_second_order(order):
    """Smooth f, torque held per period: the discrete f̂ against the continuous ESO ODE."""
    a, end = 30.0, 0.5
    f = Sine(0.5, 4.0)

    def continuous(dt):
        steps = round(end / dt)
        taus = np.array([0.2 * math.cos(3.0 * k * dt) for k in range(steps + 1)])
        gains = eso_gains(order, a)

        def h_true(t):  # ∫ τ (held) + ∫ f, from h(0) = 0
            k = min(int(t / dt), steps)
            return taus[:k].sum() * dt + taus[k] * (t - k * dt) + f.integral(0.0, t)[0]

        def rhs(t, z):
            innovation = h_true(t) - z[0]
            k = min(int(t / dt), steps)
            out = np.empty(order)
            out[0] = z[1] + taus[k] + gains[0] * innovation
            for i in range(1, order):
                out[i] = (z[i + 1] if i + 1 < order else 0.0) + gains[i] * innovation
            return out

        z = np.zeros(order)
        for k in range(steps):  # one solve per period, so the held torque has no kink inside
            z = solve_ivp(rhs, (k * dt, (k + 1) * dt), z, rtol=1e-12, atol=1e-14).y[:, -1]
        _, _, f_hat = _run(ESO, order, a, dt, steps + 1, f, torque=lambda k: taus[k])
        output = z[1] + (dt / 2 * z[2] if order >= 3 else 0.0)  # the half-period lead
        return abs(f_hat[-1] - output)

    e1, e2 = continuous(2e-3), continuous(1e-3)
    assert e1 / e2 == pytest.approx(4.0, rel=0.25)  # error ∝ Δt²


def test_the_lag_model_explains_a_lagged_actuator():
    """With τa′ = (τ − τa)/T applied and the same T in the observer, f̂ finds only f."""
    a, dt, lag = 50.0, 1e-3, 0.02
    memory = np.zeros(OBSERVER_MEMORY)
    x, tau = np.zeros(6), np.zeros(3)
    h, applied = np.zeros(3), np.zeros(3)
    for k in range(2000):
        t = k * dt
        x[3:] = h
        f_hat = estimate(t, x, ESO, 3, a, lag, IDENTITY, memory)
        tau[:] = 0.3 * math.sin(7.0 * t)
        record(t, x, tau, IDENTITY, memory)
        decay = math.exp(-dt / lag)  # exact motion of τa and of ∫τa over the period
        h = h + tau * dt + (applied - tau) * lag * (1 - decay) + 0.2 * dt
        applied = tau + (applied - tau) * decay
    assert abs(f_hat[0] - 0.2) < 1e-6


@pytest.mark.parametrize("kind,order", [(ESO, 2), (ESO, 3), (ESO, 4), (NDO, 1)])
def test_exact_on_every_axis_when_the_period_changes_within_a_run(kind, order):
    """Constant f per axis, held torque, periods alternating 1 and 2.5 ms: the update is exact
    for whatever period it is given, so the estimate converges to f on each axis to round-off."""
    a = 60.0
    f = np.array([0.5, -0.2, 0.3])
    memory = np.zeros(OBSERVER_MEMORY)
    x, tau, h = np.zeros(6), np.zeros(3), np.zeros(3)
    t = 0.0
    for k in range(1500):
        x[3:] = h
        f_hat = np.array(estimate(t, x, kind, order, a, 0.0, IDENTITY, memory))
        tau[:] = (0.1 * math.sin(k), 0.2 * math.cos(k), -0.1)
        record(t, x, tau, IDENTITY, memory)
        dt = 1e-3 if k % 2 == 0 else 2.5e-3
        h = h + (tau + f) * dt
        t += dt
    assert np.abs(f_hat - f).max() < 1e-11


def test_a_spinning_body_with_a_full_inertia_matrix():
    """The observer's model includes ω × Jω: on a body spinning at 3 rad/s with a non-diagonal
    J, a constant torque disturbance is found to 1e-5 (with the gyroscopic sign flipped, or the
    term left out, the estimate is off by about |ω × Jω| = 1e-1 N·m)."""
    from scipy.integrate import solve_ivp

    J = np.array([[0.04, 0.002, -0.001], [0.002, 0.05, 0.003], [-0.001, 0.003, 0.07]])
    f = np.array([0.05, -0.02, 0.03])
    dt, memory = 1e-3, np.zeros(OBSERVER_MEMORY)
    w = np.array([3.0, -1.0, 2.0])
    x, tau = np.zeros(6), np.zeros(3)
    for k in range(800):
        x[3:] = w
        f_hat = np.array(estimate(k * dt, x, ESO, 3, 80.0, 0.0, J, memory))
        tau[:] = -np.cross(w, J @ w) * 0.0 + 0.01 * math.sin(0.01 * k)
        record(k * dt, x, tau, J, memory)
        rhs = lambda _, v: np.linalg.solve(J, -np.cross(v, J @ v) + tau + f)  # noqa: E731
        w = solve_ivp(rhs, (0, dt), w, rtol=1e-12, atol=1e-14).y[:, -1]
    gyro = np.cross(w, J @ w)
    assert np.abs(gyro).max() > 0.05  # the term matters here
    assert np.abs(f_hat - f).max() < 1e-5


def test_no_peaking_at_the_start():
    """ĥ starts at the measured momentum: for order 2, whose step response does not overshoot,
    f̂ rises to a constant f without ever passing it."""
    _, _, f_hat = _run(ESO, 2, 200.0, 1e-3, 300, Constant(0.5))
    assert f_hat[0] == 0.0 and f_hat.max() <= 0.5 * (1 + 1e-12)
    assert f_hat[-1] == pytest.approx(0.5, abs=1e-9)


def test_a_repeated_call_at_the_same_instant_gives_the_same_estimate():
    memory = np.zeros(OBSERVER_MEMORY)
    x, tau = np.zeros(6), np.zeros(3)
    for k in range(50):
        x[3:] = 0.01 * k
        first = estimate(k * 1e-3, x, ESO, 3, 50.0, 0.0, IDENTITY, memory)
        again = estimate(k * 1e-3, x, ESO, 3, 50.0, 0.0, IDENTITY, memory)
        assert first == again
        record(k * 1e-3, x, tau, IDENTITY, memory)
