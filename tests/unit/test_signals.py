"""References and disturbances: exact derivatives and the compiled evaluation."""

import numpy as np

from prescribed.model.reference_protocol import evaluate
from prescribed.model.references import PAPER_REFERENCE
from prescribed.model.signals import Constant, Sinusoid


def test_paper_reference_is_0p3_sin_and_cos():
    t = np.linspace(0, 10, 101)
    value, _, _ = PAPER_REFERENCE(t)
    assert np.allclose(value[:, 0], 0.3 * np.sin(t), atol=1e-15)
    assert np.allclose(value[:, 1], 0.3 * np.cos(t), atol=1e-15)
    assert np.all(value[:, 2] == 0)


def test_derivatives_match_finite_differences(rng):
    s = Sinusoid(rng.normal(size=3), rng.uniform(0.1, 3, 3), rng.normal(size=3), rng.normal(size=3))
    t = rng.uniform(0, 20, 30)
    h = 1e-5
    v_p, r_p, _ = s(t + h)
    v_m, r_m, _ = s(t - h)
    _, rate, accel = s(t)
    assert np.abs((v_p - v_m) / (2 * h) - rate).max() < 1e-8
    assert np.abs((r_p - r_m) / (2 * h) - accel).max() < 1e-8


def test_compiled_evaluation_equals_numpy(rng):
    s = Sinusoid(rng.normal(size=3), rng.uniform(0.1, 3, 3), rng.normal(size=3), rng.normal(size=3))
    for t in rng.uniform(0, 20, 10):
        out = evaluate(s, t)
        v, r, a = s(t)
        assert np.allclose(out, np.concatenate([v, r, a]), rtol=1e-14, atol=1e-14)


def test_constant_has_zero_derivatives():
    c = Constant([0.1, -0.2, 0.3])
    v, r, a = c(np.array([0.0, 5.0]))
    assert np.all(v == [0.1, -0.2, 0.3]) and not r.any() and not a.any()
