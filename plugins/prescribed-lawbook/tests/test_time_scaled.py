"""The time-scale redesign of the Bhat-Bernstein law: identity with its base system, deadline."""

from __future__ import annotations

import numpy as np
import prescribed as ps
import pytest
from prescribed.testing import check_law
from scipy.integrate import solve_ivp

from prescribed_lawbook import TimeScaledFiniteTime
from prescribed_lawbook.time_scaled import base_time, time_scale

from conftest import attitude_error

ZERO = ps.Constant(np.zeros(3))


def _euler_rates(state):
    """Θ̇ = S(Θ) ω, eq. (2) of the seed paper, for one state (φ, θ, ψ, p, q, r)."""
    phi, theta = state[0], state[1]
    s = np.array(
        [
            [1.0, np.sin(phi) * np.tan(theta), np.cos(phi) * np.tan(theta)],
            [0.0, np.cos(phi), -np.sin(phi)],
            [0.0, np.sin(phi) / np.cos(theta), np.cos(phi) / np.cos(theta)],
        ]
    )
    return s @ state[3:]


def _base_solution(law, e0, e0_prime, tau):
    """e(τ) of the base system (1), e″ = −k1 sig(e)^a1 − k2 sig(e′)^a2, at the times ``tau``."""

    def sig(x, r):
        return np.sign(x) * np.abs(x) ** r

    def rhs(_, y):
        return [y[1], -law.k1 * sig(y[0], law.a1) - law.k2 * sig(y[1], law.a2)]

    solution = solve_ivp(
        rhs, (0.0, tau[-1]), [e0, e0_prime], t_eval=tau, method="LSODA", rtol=1e-10, atol=1e-12
    )
    return solution.y[0]


def test_time_scale_and_its_bound():
    """κ = 1/(T_c − t) and κ̇/κ = κ before T_c − δ; κ = 1/δ, κ̇ = 0 from then on; κ ≤ 1/δ."""
    ts, delta = 6.0, 0.2
    for t in (0.0, 1.0, 5.0, 5.79):
        rate, growth = time_scale.py_func(t, ts, delta)
        assert rate == pytest.approx(1.0 / (ts - t)) and growth == rate
    for t in (5.81, 5.9, 6.0, 9.0):
        assert time_scale.py_func(t, ts, delta) == (1.0 / delta, 0.0)
    rates = [time_scale.py_func(t, ts, delta)[0] for t in np.linspace(0.0, 10.0, 2001)]
    assert max(rates) <= TimeScaledFiniteTime(ts=ts, min_time_to_go=delta).peak_gain
    assert base_time(0.0, ts) == 0.0
    assert base_time(ts * (1.0 - np.exp(-2.0)), ts) == pytest.approx(2.0)


def _distance_to_base_solution(law, initial, dt):
    """max over t < T_c − δ and axes of |e(t) − e_base(τ(t))| per run, rad, control period dt."""
    time, _, result = attitude_error(law, initial, law.ts, reference=ZERO, dt=dt)
    before = time < law.ts - law.min_time_to_go
    tau = np.array([base_time(t, law.ts) for t in time[before]])
    distance = np.zeros(len(initial))
    for run, state in enumerate(initial):
        for axis in range(3):
            e0, e0_dot = state[axis], _euler_rates(state)[axis]
            expected = _base_solution(law, e0, law.ts * e0_dot, tau)
            gap = np.abs(result.state[run, before, axis] - expected).max()
            distance[run] = max(distance[run], gap)
    return distance


def test_error_is_the_base_solution_in_base_time(wide_states):
    """Nominal plant: e(t) = e_base(τ(t)), e_base from (e(0), T_c ė(0)), until the freeze.

    The simulated loop holds the torque over each control period, so it meets
    the identity only as dt → 0: the gap is small and halves with dt.
    """
    law = TimeScaledFiniteTime()
    initial = wide_states[1:]  # the first one leaves the Euler plant's domain (see below)
    coarse = _distance_to_base_solution(law, initial, 1e-3)
    fine = _distance_to_base_solution(law, initial, 5e-4)
    assert coarse.max() < 0.02
    measurable = coarse > 1e-6
    assert measurable.sum() >= len(initial) - 1
    np.testing.assert_allclose(fine[measurable] / coarse[measurable], 0.5, atol=0.1)


def test_every_run_settles_before_ts(wide_states):
    """From each state inside the plant's domain, |Θ − Θd| < 1e-5 rad from T_c on."""
    law = TimeScaledFiniteTime()
    time, error, _ = attitude_error(law, wide_states[1:], law.ts + 1.0)
    assert error[:, time >= law.ts].max() < 1e-5
    assert error[:, 0].max() > 1.0


def test_a_large_initial_rate_meets_the_gimbal_lock_in_the_slow_start(wide_states):
    """θ = −1.2 rad at θ̇ = −2 rad/s: with κ(0) = 1/T_c the pitch passes π/2 (documented)."""
    result = ps.simulate(
        plant=ps.Plant(),
        controller=TimeScaledFiniteTime(),
        reference=ps.PAPER_REFERENCE,
        initial=wide_states[:1],
        duration=6.0,
        method=ps.FixedStep(dt=1e-3, record_every=0),
    )
    assert result.status[0] == ps.Status.GIMBAL_LOCK


def test_invalid_parameters_are_refused():
    with pytest.raises(ValueError, match="a2 must be in"):
        TimeScaledFiniteTime(a2=1.0)
    with pytest.raises(ValueError, match="min_time_to_go must be < ts"):
        TimeScaledFiniteTime(ts=1.0, min_time_to_go=1.0)
    with pytest.raises(ValueError, match="min_time_to_go must be > 0"):
        TimeScaledFiniteTime(min_time_to_go=0.0)


def test_passes_the_law_checks():
    check_law(TimeScaledFiniteTime())
    check_law(TimeScaledFiniteTime(ts=2.0, k1=9.0, k2=6.0, a2=0.5, min_time_to_go=0.05))
