"""Euler-angle attitude kinematics and rigid-body dynamics (eqs. 1-2 of the seed paper).

Attitude Θ = (φ roll, θ pitch, ψ yaw) are ZYX Euler angles in rad; body rates
ω = (p, q, r) in rad/s. The state vector is ``x = (φ, θ, ψ, p, q, r)``.

The matrix functions come in two forms: ``*_entries`` take scalars and return
the nine row-major entries as a tuple (used on the compiled hot path, no heap
allocation), and the array forms wrap them for users and tests.
"""

from __future__ import annotations

import numpy as np

from .._jit import jit


@jit(inline="always")
def rate_matrix_entries(phi, theta):
    """Entries of S(Θ), eq. (2): Θ̇ = S(Θ) ω, row-major 9-tuple."""
    s_phi, c_phi = np.sin(phi), np.cos(phi)
    sec_theta = 1.0 / np.cos(theta)
    t_theta = np.sin(theta) * sec_theta
    # fmt: off
    return (
        1.0, s_phi * t_theta, c_phi * t_theta,
        0.0, c_phi, -s_phi,
        0.0, s_phi * sec_theta, c_phi * sec_theta,
    )
    # fmt: on


@jit(inline="always")
def rate_matrix_inverse_entries(phi, theta):
    """Entries of S⁻¹(Θ) in closed form, row-major 9-tuple."""
    s_phi, c_phi = np.sin(phi), np.cos(phi)
    s_theta, c_theta = np.sin(theta), np.cos(theta)
    # fmt: off
    return (
        1.0, 0.0, -s_theta,
        0.0, c_phi, s_phi * c_theta,
        0.0, -s_phi, c_phi * c_theta,
    )
    # fmt: on


@jit(inline="always")
def rate_matrix_inverse_dot_entries(phi, theta, phi_dot, theta_dot):
    """Entries of d/dt S⁻¹(Θ) along Θ̇ = (φ̇, θ̇, ψ̇), row-major 9-tuple (1/s)."""
    s_phi, c_phi = np.sin(phi), np.cos(phi)
    s_theta, c_theta = np.sin(theta), np.cos(theta)
    # fmt: off
    return (
        0.0, 0.0, -c_theta * theta_dot,
        0.0, -s_phi * phi_dot, c_phi * c_theta * phi_dot - s_phi * s_theta * theta_dot,
        0.0, -c_phi * phi_dot, -s_phi * c_theta * phi_dot - c_phi * s_theta * theta_dot,
    )
    # fmt: on


@jit(inline="always")
def matvec3(m, v0, v1, v2):
    """Product of a row-major 9-tuple matrix with the vector (v0, v1, v2)."""
    return (
        m[0] * v0 + m[1] * v1 + m[2] * v2,
        m[3] * v0 + m[4] * v1 + m[5] * v2,
        m[6] * v0 + m[7] * v1 + m[8] * v2,
    )


@jit(inline="always")
def mat_t_vec3(m, v0, v1, v2):
    """Product of the transpose of a row-major 9-tuple matrix with (v0, v1, v2)."""
    return (
        m[0] * v0 + m[3] * v1 + m[6] * v2,
        m[1] * v0 + m[4] * v1 + m[7] * v2,
        m[2] * v0 + m[5] * v1 + m[8] * v2,
    )


@jit(inline="always")
def entries(m):
    """The nine row-major entries of a 3×3 array as a tuple (for :func:`matvec3`)."""
    return (m[0, 0], m[0, 1], m[0, 2], m[1, 0], m[1, 1], m[1, 2], m[2, 0], m[2, 1], m[2, 2])


@jit(inline="always")
def gyroscopic_torque(J, p, q, r):
    """ω × Jω in N·m for a row-major inertia array ``J`` of 9 entries (kg·m²)."""
    h0 = J[0] * p + J[1] * q + J[2] * r
    h1 = J[3] * p + J[4] * q + J[5] * r
    h2 = J[6] * p + J[7] * q + J[8] * r
    return (q * h2 - r * h1, r * h0 - p * h2, p * h1 - q * h0)


@jit(inline="always")
def rigid_body_rhs(x, tau0, tau1, tau2, a0, a1, a2, J, J_inv, out):
    """Right-hand side of eq. (1) written into ``out`` (shape (6,)).

    Θ̇ = S(Θ) ω and ω̇ = J⁻¹(−ω × Jω + τ) + a, where τ is the torque in N·m and
    ``a`` an extra angular acceleration in rad/s² (the disturbance after it has
    been mapped by its input matrix). ``J`` and ``J_inv`` are row-major 9-entry
    arrays.
    """
    p, q, r = x[3], x[4], x[5]
    s = rate_matrix_entries(x[0], x[1])
    out[0], out[1], out[2] = matvec3(s, p, q, r)
    g0, g1, g2 = gyroscopic_torque(J, p, q, r)
    w0, w1, w2 = matvec3(J_inv, tau0 - g0, tau1 - g1, tau2 - g2)
    out[3] = w0 + a0
    out[4] = w1 + a1
    out[5] = w2 + a2


def rate_matrix(attitude):
    """S(Θ) of eq. (2).

    Parameters
    ----------
    attitude : array_like, shape (3,)
        Θ = (φ, θ, ψ) in rad.

    Returns
    -------
    ndarray, shape (3, 3)
    """
    a = np.asarray(attitude, dtype=float)
    return np.array(rate_matrix_entries(a[0], a[1])).reshape(3, 3)


def rate_matrix_inverse(attitude):
    """S⁻¹(Θ) in closed form, shape (3, 3); ``attitude`` as in :func:`rate_matrix`."""
    a = np.asarray(attitude, dtype=float)
    return np.array(rate_matrix_inverse_entries(a[0], a[1])).reshape(3, 3)


def rate_matrix_inverse_dot(attitude, attitude_rate):
    """d/dt S⁻¹(Θ) along Θ̇ (``attitude_rate``, rad/s), shape (3, 3), in 1/s."""
    a = np.asarray(attitude, dtype=float)
    d = np.asarray(attitude_rate, dtype=float)
    return np.array(rate_matrix_inverse_dot_entries(a[0], a[1], d[0], d[1])).reshape(3, 3)


def rotation_matrix(attitude):
    """Body-to-inertial rotation R = Rz(ψ) Ry(θ) Rx(φ) for ZYX Euler angles, shape (3, 3)."""
    phi, theta, psi = np.asarray(attitude, dtype=float)
    cf, sf = np.cos(phi), np.sin(phi)
    ct, st = np.cos(theta), np.sin(theta)
    cp, sp = np.cos(psi), np.sin(psi)
    rz = np.array([[cp, -sp, 0.0], [sp, cp, 0.0], [0.0, 0.0, 1.0]])
    ry = np.array([[ct, 0.0, st], [0.0, 1.0, 0.0], [-st, 0.0, ct]])
    rx = np.array([[1.0, 0.0, 0.0], [0.0, cf, -sf], [0.0, sf, cf]])
    return rz @ ry @ rx
