"""Unit quaternions for the rigid-body attitude: ZYX Euler conversions and kinematics.

Convention: q = (w, x, y, z), scalar first, Hamilton product, rotating body
vectors into the inertial frame, R(q) = Rz(ψ) Ry(θ) Rx(φ) for the ZYX Euler
angles Θ = (φ, θ, ψ) of :mod:`prescribed.model.attitude`. The kinematics are
q̇ = ½ q ⊗ (0, ω) with ω the body rates. Angles extracted from a quaternion
are φ, ψ ∈ (−π, π] and θ ∈ [−π/2, π/2].

As in :mod:`.attitude`, the ``*_entries``-style functions take and return
scalars/tuples for compiled code; the array forms below wrap them.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike

from .._jit import jit
from .attitude import (
    gyroscopic_torque,
    matvec3,
    rate_matrix_inverse_dot_entries,
    rate_matrix_inverse_entries,
)


@jit(inline="always")
def quaternion_from_euler(phi, theta, psi):
    """q = qz(ψ) ⊗ qy(θ) ⊗ qx(φ) for ZYX Euler angles (rad), a 4-tuple (w, x, y, z)."""
    cf, sf = np.cos(0.5 * phi), np.sin(0.5 * phi)
    ct, st = np.cos(0.5 * theta), np.sin(0.5 * theta)
    cp, sp = np.cos(0.5 * psi), np.sin(0.5 * psi)
    return (
        cp * ct * cf + sp * st * sf,
        cp * ct * sf - sp * st * cf,
        cp * st * cf + sp * ct * sf,
        sp * ct * cf - cp * st * sf,
    )


@jit(inline="always")
def euler_from_quaternion(w, x, y, z):
    """ZYX Euler angles (φ, θ, ψ) in rad of a unit quaternion, φ, ψ ∈ (−π, π].

    At |θ| = π/2 only φ − ψ (θ = π/2) or φ + ψ (θ = −π/2) is defined; the
    formulas then return some pair with that combination.
    """
    phi = np.arctan2(2.0 * (w * x + y * z), 1.0 - 2.0 * (x * x + y * y))
    s = 2.0 * (w * y - z * x)
    theta = np.arcsin(min(1.0, max(-1.0, s)))
    psi = np.arctan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z))
    return phi, theta, psi


@jit(inline="always")
def quaternion_derivative(w, x, y, z, p, q, r):
    """q̇ = ½ q ⊗ (0, ω) for body rates ω = (p, q, r) in rad/s, a 4-tuple (1/s)."""
    return (
        0.5 * (-x * p - y * q - z * r),
        0.5 * (w * p + y * r - z * q),
        0.5 * (w * q + z * p - x * r),
        0.5 * (w * r + x * q - y * p),
    )


@jit(inline="always")
def reference_on_so3(ref):
    """The reference of ``ref`` = (Θd, Θ̇d, Θ̈d), shape (9,), as a law on SO(3) wants it.

    Returns
    -------
    q_d : 4-tuple
        The desired attitude quaternion (w, x, y, z).
    w_d : 3-tuple
        Desired body rates ω_d = S⁻¹(Θd) Θ̇d, rad/s (eq. 2 inverted).
    w_dot_d : 3-tuple
        ω̇_d = S⁻¹(Θd) Θ̈d + (d/dt S⁻¹(Θd)) Θ̇d, rad/s².
    """
    phi, theta = ref[0], ref[1]
    s_inv = rate_matrix_inverse_entries(phi, theta)
    s_inv_dot = rate_matrix_inverse_dot_entries(phi, theta, ref[3], ref[4])
    w_d = matvec3(s_inv, ref[3], ref[4], ref[5])
    a = matvec3(s_inv, ref[6], ref[7], ref[8])
    b = matvec3(s_inv_dot, ref[3], ref[4], ref[5])
    return (
        quaternion_from_euler(ref[0], ref[1], ref[2]),
        w_d,
        (a[0] + b[0], a[1] + b[1], a[2] + b[2]),
    )


@jit(inline="always")
def quaternion_body_rhs(y, tau0, tau1, tau2, a0, a1, a2, J, J_inv, out):
    """Right-hand side of the rigid body with quaternion kinematics, into ``out`` (7,).

    ``y = (w, x, y, z, p, q, r)``; q̇ = ½ q ⊗ (0, ω) and ω̇ = J⁻¹(−ω × Jω + τ) + a,
    the dynamics of eq. (1) unchanged (see
    :func:`prescribed.model.attitude.rigid_body_rhs` for the arguments).
    """
    p, q, r = y[4], y[5], y[6]
    out[0], out[1], out[2], out[3] = quaternion_derivative(y[0], y[1], y[2], y[3], p, q, r)
    g0, g1, g2 = gyroscopic_torque(J, p, q, r)
    w0, w1, w2 = matvec3(J_inv, tau0 - g0, tau1 - g1, tau2 - g2)
    out[4] = w0 + a0
    out[5] = w1 + a1
    out[6] = w2 + a2


@jit(inline="always")
def renormalise(y):
    """Scale y[0:4] (a quaternion) to unit norm in place."""
    n = np.sqrt(y[0] * y[0] + y[1] * y[1] + y[2] * y[2] + y[3] * y[3])
    for j in range(4):
        y[j] /= n


@jit(inline="always")
def wrap_angle(a):
    """``a`` (rad) wrapped into (−π, π]."""
    b = np.fmod(a + np.pi, 2.0 * np.pi)
    if b <= 0.0:
        b += 2.0 * np.pi
    return b - np.pi


def euler_to_quaternion(attitude: ArrayLike) -> np.ndarray:
    """Unit quaternions (w, x, y, z) of ZYX Euler angles.

    Parameters
    ----------
    attitude : array_like, shape (..., 3)
        Θ = (φ, θ, ψ) in rad.

    Returns
    -------
    ndarray, shape (..., 4)
    """
    a = np.asarray(attitude, dtype=float)
    f, t, s = 0.5 * a[..., 0], 0.5 * a[..., 1], 0.5 * a[..., 2]
    cf, sf, ct, st = np.cos(f), np.sin(f), np.cos(t), np.sin(t)
    cp, sp = np.cos(s), np.sin(s)
    return np.stack(
        [
            cp * ct * cf + sp * st * sf,
            cp * ct * sf - sp * st * cf,
            cp * st * cf + sp * ct * sf,
            sp * ct * cf - cp * st * sf,
        ],
        axis=-1,
    )


def quaternion_to_euler(quaternion: ArrayLike) -> np.ndarray:
    """ZYX Euler angles (φ, θ, ψ) in rad of quaternions of shape (..., 4), normalised first.

    Returns
    -------
    ndarray, shape (..., 3)
        φ, ψ ∈ (−π, π], θ ∈ [−π/2, π/2].
    """
    q = normalised(quaternion)
    w, x, y, z = q[..., 0], q[..., 1], q[..., 2], q[..., 3]
    phi = np.arctan2(2.0 * (w * x + y * z), 1.0 - 2.0 * (x * x + y * y))
    theta = np.arcsin(np.clip(2.0 * (w * y - z * x), -1.0, 1.0))
    psi = np.arctan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z))
    return np.stack([phi, theta, psi], axis=-1)


def wrap_angles(angles: ArrayLike) -> np.ndarray:
    """Angles (rad, any shape) wrapped into (−π, π]."""
    return np.pi - np.mod(np.pi - np.asarray(angles, dtype=float), 2 * np.pi)


def normalised(quaternion: ArrayLike) -> np.ndarray:
    """Quaternions of shape (..., 4) scaled to unit norm; raises ValueError for a zero one."""
    q = np.asarray(quaternion, dtype=float)
    if q.shape[-1:] != (4,):
        raise ValueError(f"quaternions must have 4 components (w, x, y, z), got shape {q.shape}")
    norm = np.linalg.norm(q, axis=-1, keepdims=True)
    if not np.all(np.isfinite(norm)) or np.any(norm < 1e-12):
        raise ValueError("quaternions must be finite and nonzero")
    return q / norm


def quaternion_rotation(quaternion: ArrayLike) -> np.ndarray:
    """Body-to-inertial rotation matrices R(q), shape (..., 3, 3), of quaternions (..., 4)."""
    q = normalised(quaternion)
    w, x, y, z = (q[..., i] for i in range(4))
    return np.stack(
        [
            np.stack([1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)], -1),
            np.stack([2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)], -1),
            np.stack([2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)], -1),
        ],
        axis=-2,
    )


def uniform_quaternions(rng: np.random.Generator, count: int) -> np.ndarray:
    """``count`` unit quaternions uniform on SO(3) (Shoemake 1992), shape (count, 4).

    Parameters
    ----------
    rng : numpy.random.Generator
    count : int
    """
    u1, u2, u3 = rng.random((3, count))
    a, b = np.sqrt(1.0 - u1), np.sqrt(u1)
    q = np.stack(
        [
            a * np.sin(2 * np.pi * u2),
            a * np.cos(2 * np.pi * u2),
            b * np.sin(2 * np.pi * u3),
            b * np.cos(2 * np.pi * u3),
        ],
        axis=-1,
    )
    return q * np.where(q[:, :1] < 0, -1.0, 1.0)  # any order of the four is uniform; w ≥ 0


__all__ = [
    "euler_to_quaternion",
    "normalised",
    "quaternion_rotation",
    "quaternion_to_euler",
    "uniform_quaternions",
    "wrap_angles",
]
