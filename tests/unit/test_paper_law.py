"""Eqs. (17) and (21): exact α̇, the switch at ts, and both after-ts readings."""

import numpy as np
import pytest

import prescribed as ps
from prescribed.control.paper_ppt import virtual_control
from prescribed.model.attitude import rate_matrix, rate_matrix_inverse
from prescribed.model.references import PAPER_REFERENCE
from prescribed.testing import evaluate

from ..conftest import PAPER_X0, paper_disturbance


def _ref(t):
    v, r, a = PAPER_REFERENCE(t)
    return np.concatenate([v, r, a])


def _alpha(law, t, x):
    return np.array(
        virtual_control(
            t, x, _ref(t), law.ts, law.eta1, law.c1, law.after_ts is ps.AfterTs.CORRECTED
        )
    )


def _fd_alpha_dot(law, t, x, h=1e-6):
    """Central difference of α along the plant: Θ moves with S(Θ)ω, ω held (α is ω-free)."""
    th_dot = rate_matrix(x[:3]) @ x[3:]
    xp, xm = x.copy(), x.copy()
    xp[:3] += h * th_dot
    xm[:3] -= h * th_dot
    return (_alpha(law, t + h, xp)[:3] - _alpha(law, t - h, xm)[:3]) / (2 * h)


@pytest.mark.parametrize("after_ts", list(ps.AfterTs))
def test_alpha_dot_matches_finite_difference_on_random_states(rng, after_ts):
    law = ps.PaperPPT(ts=6.0, after_ts=after_ts)
    for _ in range(200):
        x = np.concatenate([rng.uniform([-1, -1.2, -1], [1, 1.2, 1]), rng.uniform(-2, 2, 3)])
        t = rng.uniform(0, 5.9) if rng.random() < 0.6 else rng.uniform(6.0, 30)
        analytic = _alpha(law, t, x)[3:]
        err = np.abs(_fd_alpha_dot(law, t, x) - analytic).max()
        assert err < 1e-6 * max(1.0, np.abs(analytic).max())


def test_alpha_dot_matches_finite_difference_along_a_trajectory():
    law = ps.PaperPPT(ts=6.0)
    res = ps.simulate(
        plant=ps.Plant(),
        controller=law,
        reference=PAPER_REFERENCE,
        initial=PAPER_X0,
        duration=8.0,
        disturbance=paper_disturbance(ps.DisturbanceInput.ACCELERATION),
    )
    for k in range(100, 7900, 250):
        if abs(k * 1e-3 - 6.0) < 0.01:
            continue
        x = res.state[0, k]
        analytic = _alpha(law, res.time[k], x)[3:]
        err = np.abs(_fd_alpha_dot(law, res.time[k], x) - analytic).max()
        assert err < 1e-6 * max(1.0, np.abs(analytic).max())


def test_after_ts_branches_are_what_eq17_prints(rng):
    x = np.concatenate([rng.uniform(-0.5, 0.5, 3), rng.normal(size=3)])
    t = 10.0
    z1 = x[:3] - _ref(t)[:3]
    theta_d_dot = _ref(t)[3:6]
    s_inv = rate_matrix_inverse(x[:3])
    printed = _alpha(ps.PaperPPT(ts=6.0), t, x)[:3]
    corrected = _alpha(ps.PaperPPT(ts=6.0, after_ts=ps.AfterTs.CORRECTED), t, x)[:3]
    assert np.allclose(printed, s_inv @ theta_d_dot - 5.0 * z1, rtol=1e-13)
    assert np.allclose(corrected, s_inv @ (theta_d_dot - 5.0 * z1), rtol=1e-13)


def test_before_ts_branch_uses_epsilon_minus_exp(rng):
    x = np.concatenate([rng.uniform(-0.5, 0.5, 3), rng.normal(size=3)])
    t = 2.0
    z1 = x[:3] - _ref(t)[:3]
    expected = rate_matrix_inverse(x[:3]) @ (-1.76 * (1 - np.exp(-z1)) / (6.0 - t) + _ref(t)[3:6])
    assert np.allclose(_alpha(ps.PaperPPT(ts=6.0), t, x)[:3], expected, rtol=1e-13)


def test_torque_law_eq21_closes_the_loop_exactly(rng):
    """With τ of eq. (21) and d = 0, ż2 = −Sᵀz1 − η2(ε − e^(−z2))/(ts − t) (from eq. 20)."""
    law = ps.PaperPPT(ts=6.0)
    J = np.diag([0.039, 0.039, 0.071])
    for _ in range(20):
        x = np.concatenate([rng.uniform(-0.5, 0.5, 3), rng.normal(size=3)])
        t = rng.uniform(0, 5.5)
        tau = np.empty(3)
        tau[:] = evaluate(law, t, x, _ref(t))
        w = x[3:]
        w_dot = np.linalg.solve(J, -np.cross(w, J @ w) + tau)
        alpha = _alpha(law, t, x)
        z1, z2 = x[:3] - _ref(t)[:3], w - alpha[:3]
        expected = -rate_matrix(x[:3]).T @ z1 - 2.32 * (1 - np.exp(-z2)) / (6.0 - t)
        assert np.allclose(w_dot - alpha[3:], expected, rtol=1e-9, atol=1e-9)


def test_law_never_divides_by_zero_at_ts():
    law = ps.PaperPPT(ts=6.0)
    tau = np.empty(3)
    with np.errstate(all="raise"):
        for t in (6.0, np.nextafter(6.0, 7.0), 7.0):
            tau[:] = evaluate(law, t, PAPER_X0, _ref(t))
            assert np.all(np.isfinite(tau))


def test_parameter_validation_names_the_field():
    with pytest.raises(ValueError, match="ts must be finite and > 0"):
        ps.PaperPPT(ts=0.0)
    with pytest.raises(ValueError, match="inertia must be positive definite"):
        ps.PaperPPT(inertia=[0.039, -0.039, 0.071])


def test_every_controller_names_its_bad_parameter():
    cases = [
        (lambda: ps.FixedTime(p=1.5), "p must satisfy 0 < p < 1 < q"),
        (lambda: ps.FixedTime(q=0.9), "p must satisfy 0 < p < 1 < q"),
        (lambda: ps.FiniteTime(a2=1.0), "a2 must be in"),
        (lambda: ps.PredefinedTime(p=2.0), "p must be in"),
        (lambda: ps.SlidingMode(boundary="sign"), "boundary must be"),
        (lambda: ps.PTScaling(h=-1.0), "h must be finite and > 0"),
        (lambda: ps.Backstepping(c1=0.0), "c1 must be finite and > 0"),
        (lambda: ps.CascadePID(rate_p=(1.0, -1.0, 1.0)), "rate_p must be finite and ≥ 0"),
    ]
    for make, message in cases:
        with pytest.raises(ValueError, match=message):
            make()
