"""The 6-DOF multirotor: translation, attitude quaternion, body rates and rotor speeds.

State y = (p, v, q, ω, η), 13 + n entries: position p and velocity v in the
world frame (m, m/s; z up), the unit quaternion q = (w, x, y, z) (scalar first,
body to world, :mod:`prescribed.model.quaternion`), body rates ω (rad/s) and the
n rotor speeds η (rad/s). With rotor thrusts T_i = k_η η_i² along body z
(:mod:`prescribed.model.vehicle`)::

    ṗ = v
    m v̇ = −m g e₃ + R(q) (Σ T_i e₃ + D_B)
    q̇ = ½ q ⊗ (0, ω)                       (renormalised after every step)
    J ω̇ = M_B − ω × J ω,   M_B = Σ r_i × T_i e₃ + Σ d_i k_m η_i² e₃
    η̇ = (η_c − η) / τ_m                    (η = η_c when τ_m = 0)

with g = 9.81 m/s² and, where enabled, the parasitic drag
D_B = −‖v_B‖ diag(c_D) v_B of the body-frame airspeed v_B = Rᵀ(v − w), w the
wind (world frame, m/s). These are RotorPy's equations
(``Multirotor._s_dot_fn``) without rotor drag, translational lift or flapping.
"""

from __future__ import annotations

import numpy as np

from .._jit import jit
from .quaternion import quaternion_derivative
from .rotors import GRAVITY

#: Where each part of the state starts: p, v, q, ω, η.
P, V, Q, W, ETA = 0, 3, 6, 10, 13


@jit(inline="always")
def rotation_entries(w, x, y, z):
    """R(q) body to world, row-major 9-tuple, of a unit quaternion (w, x, y, z)."""
    # fmt: off
    return (1.0 - 2.0 * (y * y + z * z), 2.0 * (x * y - w * z), 2.0 * (x * z + w * y),
            2.0 * (x * y + w * z), 1.0 - 2.0 * (x * x + z * z), 2.0 * (y * z - w * x),
            2.0 * (x * z - w * y), 2.0 * (y * z + w * x), 1.0 - 2.0 * (x * x + y * y))
    # fmt: on


@jit(inline="always")
def multirotor_rhs(y, speed_cmd, vehicle, wind, drag, out):
    """ẏ of the module docstring into ``out`` (13 + n) for held commands η_c (rad/s).

    ``wind`` is the world-frame wind (3,), m/s; ``drag`` enables D_B.
    """
    n = speed_cmd.shape[0]
    qw, qx, qy, qz = y[Q], y[Q + 1], y[Q + 2], y[Q + 3]
    p, q, r = y[W], y[W + 1], y[W + 2]
    rot = rotation_entries(qw, qx, qy, qz)
    thrust, m0, m1, m2 = 0.0, 0.0, 0.0, 0.0
    k_eta, k_m, tau_m = vehicle.k_eta, vehicle.k_m, vehicle.tau_m
    pos, direction = vehicle.positions, vehicle.directions
    for i in range(n):
        eta = y[ETA + i]
        t_i = k_eta * eta * eta
        thrust += t_i
        m0 += pos[i, 1] * t_i
        m1 -= pos[i, 0] * t_i
        m2 += direction[i] * k_m * eta * eta
        if tau_m > 0.0:
            out[ETA + i] = (speed_cmd[i] - eta) / tau_m
        else:
            out[ETA + i] = 0.0
    f0, f1, f2 = 0.0, 0.0, thrust
    if drag:
        a0, a1, a2 = y[V] - wind[0], y[V + 1] - wind[1], y[V + 2] - wind[2]
        b0 = rot[0] * a0 + rot[3] * a1 + rot[6] * a2  # Rᵀ (v − w)
        b1 = rot[1] * a0 + rot[4] * a1 + rot[7] * a2
        b2 = rot[2] * a0 + rot[5] * a1 + rot[8] * a2
        speed = np.sqrt(b0 * b0 + b1 * b1 + b2 * b2)
        c = vehicle.drag
        f0 -= speed * c[0] * b0
        f1 -= speed * c[1] * b1
        f2 -= speed * c[2] * b2
    inv_m = 1.0 / vehicle.mass
    for j in range(3):
        out[P + j] = y[V + j]
        out[V + j] = (rot[3 * j] * f0 + rot[3 * j + 1] * f1 + rot[3 * j + 2] * f2) * inv_m
    out[V + 2] -= GRAVITY
    d = quaternion_derivative(qw, qx, qy, qz, p, q, r)
    for j in range(4):
        out[Q + j] = d[j]
    J, J_inv = vehicle.inertia, vehicle.inertia_inverse
    h0 = J[0, 0] * p + J[0, 1] * q + J[0, 2] * r
    h1 = J[1, 0] * p + J[1, 1] * q + J[1, 2] * r
    h2 = J[2, 0] * p + J[2, 1] * q + J[2, 2] * r
    e0 = m0 - (q * h2 - r * h1)
    e1 = m1 - (r * h0 - p * h2)
    e2 = m2 - (p * h1 - q * h0)
    for j in range(3):
        out[W + j] = J_inv[j, 0] * e0 + J_inv[j, 1] * e1 + J_inv[j, 2] * e2


@jit(inline="always")
def renormalise_attitude(y):
    """Project the quaternion part of the state back onto ‖q‖ = 1, in place."""
    norm = np.sqrt(y[Q] ** 2 + y[Q + 1] ** 2 + y[Q + 2] ** 2 + y[Q + 3] ** 2)
    for j in range(4):
        y[Q + j] /= norm


def multirotor_derivative(state, speed_cmd, vehicle, wind=(0.0, 0.0, 0.0), drag=False):
    """ẏ of the module docstring for one state (13 + n,), from Python (tests, checks)."""
    out = np.empty(len(state))
    multirotor_rhs(
        np.asarray(state, dtype=float),
        np.asarray(speed_cmd, dtype=float),
        vehicle.as_record(),
        np.asarray(wind, dtype=float),
        bool(drag),
        out,
    )
    return out
