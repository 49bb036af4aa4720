"""The γ class of Aldana-López et al. (2019) and its predefined-time cascade."""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest
from prescribed.control.settling import least_fixed_time_bound, polyakov_bound
from prescribed.testing import check_law
from scipy.integrate import quad

from prescribed_lawbook import GammaPredefined, gamma_constant
from prescribed_lawbook.gamma import shaping, shaping_slope

from conftest import attitude_error, finite_difference

# (α, β, p, q, k) with kp < 1 < kq, spread over the class
CLASS = [
    (1.0, 1.0, 0.5, 1.0, 1.5),
    (2.0, 0.5, 0.3, 2.0, 1.0),
    (0.7, 3.0, 0.2, 0.9, 2.5),
    (1.0, 1.0, 0.5, 1.5, 1.5),
    (5.0, 0.2, 0.6, 1.4, 1.2),
]


def _settling_time(x0, t_c, alpha, beta, p, q, k):
    """∫₀^|x0| dx / Φ(x): when ẋ = −Φ(x) reaches 0 from x0, s.

    Integrated in s = ln x from x = 1e-12 (the piece below it, where
    Φ ≈ (γ/T_c) α^k x^(kp), in closed form).
    """
    gain = gamma_constant(alpha, beta, p, q, k) / t_c
    low = 1e-12
    head = low ** (1.0 - k * p) / (gain * alpha**k * (1.0 - k * p))
    body, _ = quad(
        lambda s: math.exp(s) / (gain * (alpha * math.exp(p * s) + beta * math.exp(q * s)) ** k),
        math.log(low),
        math.log(abs(x0)),
        limit=400,
        epsabs=1e-13,
    )
    return head + body


@pytest.mark.parametrize("alpha,beta,p,q,k", CLASS)
def test_gamma_is_the_integral_of_the_inverse_rate(alpha, beta, p, q, k):
    """Eq. (2) equals ∫₀^∞ dx/(α x^p + β x^q)^k, integrated numerically."""
    integral = sum(
        quad(lambda x: 1.0 / (alpha * x**p + beta * x**q) ** k, a, b, limit=400)[0]
        for a, b in ((0.0, 1.0), (1.0, np.inf))
    )
    assert gamma_constant(alpha, beta, p, q, k) == pytest.approx(integral, rel=1e-7)


def test_default_gamma_is_four():
    """α = β = 1, p = 1/2, q = 1, k = 3/2: γ = Γ(1/2) Γ(1) / (Γ(3/2) · 1/2) = 4."""
    assert GammaPredefined().gamma == pytest.approx(4.0, rel=1e-14)


@pytest.mark.parametrize(
    "alpha,beta,p,q", [(2.0, 1.0, 0.7, 1.5), (8.0, 4.0, 0.7, 1.5), (1.0, 3.0, 0.4, 2.5)]
)
def test_k1_is_the_least_bound_of_polyakovs_class_and_below_polyakovs_estimate(alpha, beta, p, q):
    """The paper's first two claims: for k = 1, γ is the least bound, below Polyakov's estimate."""
    gamma = gamma_constant(alpha, beta, p, q, 1.0)
    assert gamma == pytest.approx(least_fixed_time_bound(alpha, beta, p, q), rel=1e-12)
    assert gamma < polyakov_bound(alpha, beta, p, q)


@pytest.mark.parametrize("alpha,beta,p,q,k", CLASS)
def test_settling_time_stays_below_tc_and_approaches_it(alpha, beta, p, q, k):
    """The predefined-time claim: T(x0) < T_c, increasing in |x0|, → T_c as |x0| → ∞."""
    t_c = 2.5
    x0 = [1e-3, 0.1, 1.0, 10.0, 1e3, 1e6, 1e9]
    times = [_settling_time(x, t_c, alpha, beta, p, q, k) for x in x0]
    assert all(b > a for a, b in itertools.pairwise(times))
    assert max(times) < t_c
    assert times[-1] > 0.99 * t_c


def test_phi_is_odd_increasing_and_its_slope_is_its_derivative():
    law = GammaPredefined()
    args = (law.t1, law.gamma, law.alpha, law.beta, law.p, law.q, law.k)
    x = np.concatenate([-np.logspace(1, -4, 40), [0.0], np.logspace(-4, 1, 40)])
    phi = np.array([shaping.py_func(v, *args) for v in x])
    assert shaping.py_func(0.0, *args) == 0.0
    np.testing.assert_allclose([shaping.py_func(-v, *args) for v in x], -phi, rtol=0, atol=0)
    assert np.all(np.diff(phi) > 0)
    for v in (-3.0, -0.4, 0.02, 0.5, 2.0):
        numeric = finite_difference(lambda s: shaping.py_func(s, *args), v, h=1e-7 * max(1, abs(v)))
        assert shaping_slope.py_func(v, *args) == pytest.approx(numeric, rel=1e-6)


def test_kp_below_one_half_is_refused():
    with pytest.raises(ValueError, match="k·p must be ≥ 1/2"):
        GammaPredefined(p=0.3, k=1.0)
    with pytest.raises(ValueError, match="kp < 1 < kq"):
        GammaPredefined(p=0.5, q=0.6, k=1.5)


def test_every_run_settles_by_t1_plus_t2(wide_states):
    """Nominal plant, no disturbance: |Θ − Θd| < 1e-5 rad from T1 + T2 on, every state."""
    law = GammaPredefined()
    time, error, _ = attitude_error(law, wide_states, law.settling_bound + 1.0)
    after = time >= law.settling_bound
    assert error[:, after].max() < 1e-5
    assert error[:, 0].max() > 1.0  # the states start far from the reference


def test_passes_the_law_checks():
    check_law(GammaPredefined())
    check_law(GammaPredefined(t1=1.0, t2=0.5, alpha=2.0, beta=0.5, p=0.6, q=1.2, k=1.0))


def test_gamma_matches_the_closed_form_for_symmetric_exponents():
    """k = 1, α = β = 1, exponents 1 ∓ p: γ = Γ(1/2)²/(2p) = π/(2p)."""
    for p in (0.1, 0.25, 0.5):
        assert gamma_constant(1.0, 1.0, 1.0 - p, 1.0 + p, 1.0) == pytest.approx(math.pi / (2 * p))
