"""Kinematics of eq. (2): S, S⁻¹, d/dt S⁻¹, and the rigid-body right-hand side."""

import numpy as np
import pytest

from prescribed.model.attitude import (
    rate_matrix,
    rate_matrix_inverse,
    rate_matrix_inverse_dot,
    rigid_body_rhs,
    rotation_matrix,
)


def test_rate_matrix_times_inverse_is_identity_on_a_grid():
    worst = 0.0
    for phi in np.linspace(-np.pi, np.pi, 25):
        for theta in np.linspace(-1.5, 1.5, 25):
            att = (phi, theta, 0.7)
            product = rate_matrix(att) @ rate_matrix_inverse(att)
            worst = max(worst, np.abs(product - np.eye(3)).max())
    assert worst < 1e-12


def test_inverse_derivative_matches_central_difference(rng):
    for _ in range(50):
        att = rng.uniform([-3, -1.4, -3], [3, 1.4, 3])
        att_dot = rng.normal(size=3)
        h = 1e-6
        plus, minus = rate_matrix_inverse(att + h * att_dot), rate_matrix_inverse(att - h * att_dot)
        fd = (plus - minus) / (2 * h)
        assert np.abs(fd - rate_matrix_inverse_dot(att, att_dot)).max() < 1e-8


def test_rate_matrix_matches_rotation_kinematics(rng):
    """Ṙ = R [ω]× for R = Rz Ry Rx and Θ̇ = S(Θ) ω (eq. 2 is the ZYX convention)."""
    for _ in range(20):
        att = rng.uniform([-3, -1.3, -3], [3, 1.3, 3])
        omega = rng.normal(size=3)
        h = 1e-6
        att_dot = rate_matrix(att) @ omega
        r_dot = (rotation_matrix(att + h * att_dot) - rotation_matrix(att - h * att_dot)) / (2 * h)
        wx, wy, wz = omega
        skew = np.array([[0, -wz, wy], [wz, 0, -wx], [-wy, wx, 0]])
        assert np.abs(r_dot - rotation_matrix(att) @ skew).max() < 1e-8


@pytest.mark.parametrize(
    "inertia",
    [
        np.diag([0.039, 0.039, 0.071]),
        np.array([[0.05, 0.004, -0.002], [0.004, 0.04, 0.001], [-0.002, 0.001, 0.07]]),
    ],
)
def test_rigid_body_rhs_is_euler_equation(rng, inertia):
    j_inv = np.linalg.inv(inertia)
    for _ in range(10):
        x = np.concatenate([rng.uniform(-1, 1, 3), rng.normal(size=3)])
        tau, acc = rng.normal(size=3), rng.normal(size=3)
        out = np.empty(6)
        rigid_body_rhs(x, *tau, *acc, inertia.ravel(), j_inv.ravel(), out)
        w = x[3:]
        expected = j_inv @ (-np.cross(w, inertia @ w) + tau) + acc
        assert np.allclose(out[3:], expected, rtol=1e-13, atol=1e-13)
        assert np.allclose(out[:3], rate_matrix(x[:3]) @ w, rtol=1e-13, atol=1e-13)
