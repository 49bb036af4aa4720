"""Pieces shared by the laws that shape the Euler-angle error dynamics.

With Θ̈ = Ṡω + S ω̇ and ω̇ = J⁻¹(−ω×Jω + τ), the torque

    τ = ω×Jω + J S⁻¹(Θ) (v − Ṡ(Θ) ω),   Ṡ ω = −S (d/dt S⁻¹) S ω,

gives Θ̈ = v exactly for the controller's model J (the disturbance aside).
Laws then choose the Euler-angle acceleration v per axis.

Such a law writes one axis as ``axis(t, e, ė, Θ̈d, p) -> v`` and its torque is
``axis_torque(t, x, ref, p, axis, tau)``. The law's entry point is what is
cached on disk (see :mod:`prescribed.blocks.compile`), so ``axis_torque`` itself,
which takes a compiled function as an argument, needs no cache of its own.
"""

from __future__ import annotations

import numpy as np

from .._jit import jit
from ..model.attitude import (
    entries,
    gyroscopic_torque,
    matvec3,
    rate_matrix_entries,
    rate_matrix_inverse_dot_entries,
    rate_matrix_inverse_entries,
)


@jit(inline="always")
def sig(x, power):
    """|x|^power · sign(x), with sig(0) = 0."""
    return np.sign(x) * np.abs(x) ** power


@jit(inline="always")
def euler_errors(x, ref):
    """(e, ė) per axis: e = Θ − Θd and ė = S(Θ)ω − Θ̇d, each a 3-tuple (rad, rad/s)."""
    s = rate_matrix_entries(x[0], x[1])
    d0, d1, d2 = matvec3(s, x[3], x[4], x[5])
    e = (x[0] - ref[0], x[1] - ref[1], x[2] - ref[2])
    e_dot = (d0 - ref[3], d1 - ref[4], d2 - ref[5])
    return e, e_dot


@jit(inline="always")
def computed_torque(x, inertia, v0, v1, v2, tau):
    """τ giving Euler-angle acceleration Θ̈ = v for the 3×3 inertia J (kg·m²), N·m."""
    J = entries(inertia)
    phi, theta = x[0], x[1]
    s = rate_matrix_entries(phi, theta)
    att_dot = matvec3(s, x[3], x[4], x[5])
    s_inv_dot = rate_matrix_inverse_dot_entries(phi, theta, att_dot[0], att_dot[1])
    m = matvec3(s_inv_dot, att_dot[0], att_dot[1], att_dot[2])
    sdw = matvec3(s, -m[0], -m[1], -m[2])  # Ṡ ω
    s_inv = rate_matrix_inverse_entries(phi, theta)
    w = matvec3(s_inv, v0 - sdw[0], v1 - sdw[1], v2 - sdw[2])
    jw = matvec3(J, w[0], w[1], w[2])
    g = gyroscopic_torque(J, x[3], x[4], x[5])
    tau[0] = g[0] + jw[0]
    tau[1] = g[1] + jw[1]
    tau[2] = g[2] + jw[2]


@jit(inline="always")
def cascade_acceleration(accel_ref, e_dot, shaping_slope, rate_feedback):
    """Euler acceleration of a two-stage cascade, one axis.

    The first stage asks for ė = −φ(e); the second drives z = ė + φ(e) by
    ż = −ψ(z). Then ë = −φ′(e) ė − ψ(z), so v = Θ̈d − φ′(e) ė − ψ(z).
    Arguments: Θ̈d, ė, φ′(e), ψ(z).
    """
    return accel_ref - shaping_slope * e_dot - rate_feedback


@jit(inline="always", cache=False)
def axis_torque(t, x, ref, p, axis, tau):
    """τ of eq. (1) for the Euler acceleration ``axis`` asks per axis, into ``tau`` (N·m).

    ``axis(t, e, ė, Θ̈d, p)`` is a compiled function returning v for one axis.
    """
    e, e_dot = euler_errors(x, ref)
    computed_torque(
        x,
        p.inertia,
        axis(t, e[0], e_dot[0], ref[6], p),
        axis(t, e[1], e_dot[1], ref[7], p),
        axis(t, e[2], e_dot[2], ref[8], p),
        tau,
    )
