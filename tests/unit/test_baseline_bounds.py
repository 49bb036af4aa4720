"""The fixed-time, predefined-time and scaling laws against their mathematics.

Settling-time bounds against fine-step simulation of the disturbance-free
double integrator (Euler plant, exact inertia model), the growth of the ideal
torque along the sliding surface and along the exact closed loop by fitted
log-log slopes, and the parameter checks that keep the torque bounded.
"""

import warnings

import numpy as np
import pytest
from scipy.integrate import quad, solve_ivp
from scipy.linalg import expm

import prescribed as ps
from prescribed.control.pt_scaling import UnboundedTorqueWarning
from prescribed.control.settling import least_fixed_time_bound, polyakov_bound
from prescribed.model.plant import PAPER_INERTIA
from prescribed.testing import evaluate

J_XX = float(np.asarray(PAPER_INERTIA).reshape(-1)[0])
ZERO_REF = ps.Constant(np.zeros(3))


def _states(rng, n):
    return np.column_stack(
        [rng.uniform([-1, -1.2, -1], [1, 1.2, 1], (n, 3)), rng.uniform(-2, 2, (n, 3))]
    )


def _settling(law, initial, duration, dt=1e-4, reference=ps.PAPER_REFERENCE):
    res = ps.simulate(
        plant=ps.Plant(),
        controller=law,
        reference=reference,
        initial=initial,
        duration=duration,
        method=ps.FixedStep(dt=dt, record_every=0),
        tol=1e-3,
    )
    assert np.all(res.status == 0)
    return res.metrics[:, ps.METRIC_NAMES.index("settling_time")]


def _slope(x, y):
    return np.polyfit(np.log(x), np.log(np.abs(y)), 1)[0]


# --- bounds of the scalar fixed-time system -----------------------------------------------


def test_fixed_time_bounds_of_the_default_gains():
    law = ps.FixedTime()
    assert law.settling_bound == pytest.approx(1 / 0.6 + 2 + 1 / 2.4 + 0.5, rel=1e-12)
    assert law.settling_bound == pytest.approx(4.5833, abs=1e-4)
    assert law.tight_settling_bound == pytest.approx(3.4452, abs=1e-4)


@pytest.mark.parametrize(
    "alpha, beta, p, q",
    [(2.0, 1.0, 0.7, 1.5), (8.0, 4.0, 0.7, 1.5), (1.0, 3.0, 0.5, 2.0), (0.5, 0.2, 0.9, 1.2)],
)
def test_least_bound_is_the_scalar_worst_case(alpha, beta, p, q):
    """∫₀^∞ dx/(αx^p + βx^q) in closed form; simulated settling stays below and reaches it."""
    least = least_fixed_time_bound(alpha, beta, p, q)
    integral = (
        quad(lambda x: 1 / (alpha * x**p + beta * x**q), 0, 1)[0]
        + quad(lambda x: 1 / (alpha * x**p + beta * x**q), 1, np.inf)[0]
    )
    assert least == pytest.approx(integral, rel=1e-8)
    assert polyakov_bound(alpha, beta, p, q) > least

    # ẋ = −αx^p − βx^q for x > 0, integrated in y = ln x down to x = e^−60, where the time
    # left, ∫₀^x dx/(αx^p + βx^q) = x^(1−p)/(α(1 − p)) to a relative 1e-20, is added.
    def rhs(t, y):
        x = np.exp(max(y[0], -700.0))
        return [-(alpha * x ** (p - 1) + beta * x ** (q - 1))]

    def reached(t, y):
        return y[0] + 60.0

    reached.terminal = True
    x0 = np.geomspace(1e-2, 1e12, 15)
    times = np.array(
        [
            solve_ivp(
                rhs,
                (0, least),
                [np.log(x)],
                events=reached,
                rtol=1e-10,
                atol=1e-12,
                method="DOP853",
            ).t_events[0][0]
            for x in x0
        ]
    ) + np.exp(-60.0) ** (1 - p) / (alpha * (1 - p))
    assert np.all(np.diff(times) > 0)  # the settling time grows with x0 ...
    assert times.max() <= least  # ... stays below the least bound ...
    beyond = x0[-1] ** (1 - q) / (beta * (q - 1))  # ≥ the time from x0 = ∞ to x0[-1]
    assert least - times.max() <= 1.01 * beyond + 1e-9  # ... and nears it


# --- settling of the cascades on the disturbance-free double integrator ------------------


@pytest.mark.parametrize("p", [0.5, 0.7, 0.9])
def test_fixed_time_cascade_settles_within_both_bounds(rng, p):
    law = ps.FixedTime(p=p)
    x0 = _states(rng, 40)
    big = np.zeros((4, 6))
    big[:, 0], big[:, 3] = (-100, 100, 3, -3), (1e3, -1e3, -1e2, 1e2)  # roll only: S = I
    settling = np.concatenate(
        [_settling(law, x0, 6.0), _settling(law, big, 6.0, reference=ZERO_REF)]
    )
    assert settling.max() <= law.tight_settling_bound <= law.settling_bound


@pytest.mark.parametrize("p", [0.1, 0.25, 0.5])
def test_predefined_time_cascade_settles_before_its_bound(rng, p):
    law = ps.PredefinedTime(p=p)
    settling = _settling(law, _states(rng, 40), 5.0)
    assert settling.max() < law.settling_bound == 4.0


# --- the ideal torque on the sliding surface z = 0 ----------------------------------------


def _surface_acceleration(law, phi, errors):
    """v = Θ̈ the law asks for on z = 0 (roll only, ė = −φ(e)), rad/s²."""
    return (
        np.array(
            [evaluate(law, 0.0, np.array([e, 0, 0, -phi(e), 0, 0]), np.zeros(9))[0] for e in errors]
        )
        / J_XX
    )


@pytest.mark.parametrize("p", [0.5, 0.7, 0.9])
def test_fixed_time_surface_acceleration_grows_like_e_to_2p_minus_1(p):
    law = ps.FixedTime(p=p, epsilon=1e-20)

    def phi(e):
        return law.alpha1 * np.sign(e) * abs(e) ** p + law.beta1 * np.sign(e) * abs(e) ** law.q

    errors = np.geomspace(1e-12, 1e-8, 5)
    assert _slope(errors, _surface_acceleration(law, phi, errors)) == pytest.approx(
        2 * p - 1, abs=0.01
    )


@pytest.mark.parametrize("p", [0.25, 0.4, 0.5])
def test_predefined_time_surface_acceleration_grows_like_e_to_1_minus_2p(p):
    law = ps.PredefinedTime(p=p, epsilon=1e-20)

    def phi(e):
        return np.exp(abs(e) ** p) * np.sign(e) * abs(e) ** (1 - p) / (law.t1 * p)

    errors = np.geomspace(1e-14, 1e-10, 5)  # exp(|e|^p) ≈ 1 there
    v = _surface_acceleration(law, phi, errors)
    assert _slope(errors, v) == pytest.approx(1 - 2 * p, abs=0.01)
    if p == 0.5:  # bounded but discontinuous: ±2/T1² on either side of e = 0
        assert np.abs(v) == pytest.approx(2 / law.t1**2, rel=1e-3)


def test_laws_refuse_exponents_with_unbounded_surface_torque():
    with pytest.raises(ValueError, match=r"p must be in \(0, 1/2\], got p=0.8.*\|e\|\^\(1 − 2p\)"):
        ps.PredefinedTime(p=0.8)
    with pytest.raises(ValueError, match="at p = 1 φ jumps at e = 0"):
        ps.PredefinedTime(p=1.0)
    with pytest.raises(ValueError, match=r"p must be ≥ 1/2, got p=0.3.*\|e\|\^\(2p − 1\)"):
        ps.FixedTime(p=0.3)
    assert ps.PredefinedTime(p=0.5).p == 0.5 and ps.FixedTime(p=0.5).p == 0.5


# --- pt-scaling: the torque as t → ts ----------------------------------------------------


def _scaling_acceleration(law, to_go):
    """v along the exact disturbance-free closed loop, roll only, at ts − t = to_go, rad/s²."""
    k1, k2, h, ts = law.k1, law.k2, law.h, law.ts
    a = np.array([[-k1, 1.0], [-1.0, -k2]])  # ẇ1 = −k1 w1 + w2, ẇ2 = −k2 w2 − w1
    w0 = np.array([0.3, (k1 + h / ts) * 0.3])  # e(0) = 0.3 rad, ė(0) = 0, μ(0) = 1
    out = []
    for s in to_go:
        t = ts - s
        e, z = expm(a * t) @ w0 / (ts / s) ** h
        e_dot = z - (k1 + h / s) * e
        out.append(evaluate(law, t, np.array([e, 0, 0, e_dot, 0, 0]), np.zeros(9))[0] / J_XX)
    return np.array(out)


@pytest.mark.parametrize("h", [0.5, 1.0, 1.5, 2.0, 3.0])
def test_scaling_torque_grows_like_time_to_go_to_h_minus_2_unless_h_is_1(h):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", UnboundedTorqueWarning)
        law = ps.PTScaling(ts=1.0, h=h)
    to_go = np.geomspace(1e-8, 1e-4, 5)
    slope = _slope(to_go, _scaling_acceleration(law, to_go))
    assert slope == pytest.approx(0.0 if h == 1.0 else h - 2.0, abs=0.02)
    assert (slope >= -0.02) == (h == 1.0 or h >= 2.0)  # bounded exactly for h = 1, h ≥ 2


def test_scaling_warns_only_for_an_unbounded_ideal_torque():
    for h in (0.5, 1.5, 1.99):
        with pytest.warns(UnboundedTorqueWarning, match=f"h={h} with min_time_to_go = 0"):
            ps.PTScaling(h=h)
    with warnings.catch_warnings():
        warnings.simplefilter("error", UnboundedTorqueWarning)
        for kwargs in ({}, {"h": 1.0}, {"h": 3.0}, {"h": 1.5, "min_time_to_go": 0.05}):
            ps.PTScaling(**kwargs)
