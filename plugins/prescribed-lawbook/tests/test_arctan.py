"""The arctan class: closed-form settling time, and its predefined-time cascade."""

from __future__ import annotations

import itertools

import numpy as np
import prescribed as ps
import pytest
from prescribed.testing import check_law
from scipy.integrate import solve_ivp

from prescribed_lawbook import ArctanPredefined, gamma_constant
from prescribed_lawbook import gamma as gamma_module
from prescribed_lawbook.arctan import shaping, shaping_slope, stage_settling_time

from conftest import attitude_error, finite_difference


@pytest.mark.parametrize("p", [0.2, 0.5, 0.8])
@pytest.mark.parametrize("x0", [1e-2, 0.7, 5.0, 300.0])
def test_scalar_system_settles_at_the_closed_form_time(p, x0):
    """Eq. (2): ẋ = −Φ(x) from x0 reaches 0 at (2 T_c/π) arctan(|x0|^p), integrated numerically."""
    t_c = 2.0
    arrival = stage_settling_time(x0, t_c, p)
    solution = solve_ivp(
        lambda t, x: [-shaping.py_func(x[0], t_c, p)],
        (0.0, arrival),
        [x0],
        method="LSODA",
        rtol=1e-10,
        atol=1e-14,
        dense_output=True,
    )
    # before the arrival time the state is still positive; at it, gone (to the solver's accuracy)
    assert solution.sol(0.9 * arrival)[0] > 0.0
    assert abs(solution.y[0, -1]) < 1e-4 * x0


def test_settling_time_stays_below_tc_and_approaches_it():
    t_c, p = 3.0, 0.5
    times = [stage_settling_time(x, t_c, p) for x in (1e-3, 1.0, 1e2, 1e6, 1e12)]
    assert all(b > a for a, b in itertools.pairwise(times))
    assert times[-1] < t_c and times[-1] > 0.999 * t_c
    assert stage_settling_time(1.0, t_c, p) == pytest.approx(t_c / 2)  # arctan 1 = π/4


def test_is_the_symmetric_member_of_the_gamma_class():
    """k = 1, α = β = 1, exponents 1 − p and 1 + p of the γ class, where γ = π/(2p)."""
    t_c = 1.7
    for p in (0.25, 0.5):
        gamma = gamma_constant(1.0, 1.0, 1.0 - p, 1.0 + p, 1.0)
        for x in (-2.0, -0.3, 1e-3, 0.8, 4.0):
            assert shaping.py_func(x, t_c, p) == pytest.approx(
                gamma_module.shaping.py_func(x, t_c, gamma, 1.0, 1.0, 1.0 - p, 1.0 + p, 1.0),
                rel=1e-13,
            )


def test_phi_is_odd_increasing_and_its_slope_is_its_derivative():
    t_c, p = 3.0, 0.5
    x = np.concatenate([-np.logspace(1, -4, 40), [0.0], np.logspace(-4, 1, 40)])
    phi = np.array([shaping.py_func(v, t_c, p) for v in x])
    assert shaping.py_func(0.0, t_c, p) == 0.0
    np.testing.assert_array_equal([shaping.py_func(-v, t_c, p) for v in x], -phi)
    assert np.all(np.diff(phi) > 0)
    for v in (-3.0, -0.4, 0.02, 0.5, 2.0):  # ε = 0 away from 0: the exact derivative
        step = 1e-7 * max(1.0, abs(v))
        numeric = finite_difference(lambda s: shaping.py_func(s, t_c, p), v, h=step)
        assert shaping_slope.py_func(v, t_c, p, 0.0) == pytest.approx(numeric, rel=1e-6)


def test_from_the_surface_the_error_arrives_at_the_closed_form_time():
    """z(0) = 0 (ė = −Φ_T1(e)) on roll alone: e crosses 1e-3 rad when eq. (2) says it does."""
    law = ArctanPredefined()
    e0 = np.array([0.05, 0.3, 1.0, 1.5])
    initial = np.zeros((len(e0), 6))
    initial[:, 0] = e0
    initial[:, 3] = [-shaping.py_func(e, law.t1, law.p) for e in e0]  # θ = 0: φ̇ = p
    level = 1e-3
    time, error, _ = attitude_error(law, initial, 4.0, reference=ps.Constant(np.zeros(3)))
    expected = [
        stage_settling_time(e, law.t1, law.p) - stage_settling_time(level, law.t1, law.p)
        for e in e0
    ]
    crossed = [time[np.argmax(run < level)] for run in error]
    np.testing.assert_allclose(crossed, expected, atol=5e-3)


def test_every_run_settles_by_t1_plus_t2(wide_states):
    """Nominal plant, no disturbance: |Θ − Θd| < 1e-5 rad from T1 + T2 on, every state."""
    law = ArctanPredefined()
    time, error, _ = attitude_error(law, wide_states, law.settling_bound + 1.0)
    assert error[:, time >= law.settling_bound].max() < 1e-5
    assert error[:, 0].max() > 1.0


def test_p_above_one_half_is_refused():
    with pytest.raises(ValueError, match=r"p must be in \(0, 1/2\]"):
        ArctanPredefined(p=0.6)


def test_passes_the_law_checks():
    check_law(ArctanPredefined())
    check_law(ArctanPredefined(t1=1.0, t2=0.3, p=0.25))
