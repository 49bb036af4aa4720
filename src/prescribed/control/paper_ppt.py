"""The seed paper's practically prescribed-time backstepping law, eqs. (17) and (21).

Errors (eqs. 12-13): z1 = Θ − Θd, z2 = ω − α.

Virtual law (17), with ε = [1, 1, 1]ᵀ and ε − e^(−z1) taken elementwise::

    α = S⁻¹(Θ) (−η1 (ε − e^(−z1)) / (ts − t) + Θ̇d)     t0 ≤ t < ts
    α = S⁻¹(Θ) Θ̇d − c1 z1                               t ≥ ts   (as printed)
    α = S⁻¹(Θ) (Θ̇d − c1 z1)                             t ≥ ts   (corrected)

Torque law (21)::

    τ = ω×Jω + J (α̇ − Sᵀ(Θ) z1 − η2 (ε − e^(−z2)) / (ts − t))   t0 ≤ t < ts
    τ = ω×Jω + J (α̇ − Sᵀ(Θ) z1 − c2 z2 − z2)                    t ≥ ts

The after-ts branch of (17) as printed omits S⁻¹ on the c1 z1 term, so that
ż1 = −c1 S(Θ) z1 + S(Θ) z2 rather than the −c1 z1 + S(Θ) z2 that eq. (18)'s
Lyapunov step assumes; ``AfterTs.CORRECTED`` applies S⁻¹ to both terms.

α̇ is the exact time derivative of α along the plant, through S⁻¹(Θ), z1,
1/(ts − t), Θ̇d and Θ̈d, using Θ̇ = S(Θ)ω; it does not depend on the
disturbance. The pre-ts branch is taken only when t < ts, so 1/(ts − t) is
never evaluated at t ≥ ts.
"""

from __future__ import annotations

import enum
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from .._checks import ArrayField, enum_member, freeze_fields
from .._from_plant import from_plant
from .._jit import jit
from ..blocks.layout import enum_code
from ..model.attitude import (
    entries,
    gyroscopic_torque,
    mat_t_vec3,
    matvec3,
    rate_matrix_entries,
    rate_matrix_inverse_dot_entries,
    rate_matrix_inverse_entries,
)
from .law import law


class AfterTs(enum.Enum):
    """Which after-ts virtual law (17) to use."""

    AS_PRINTED = "as-printed"  #: α = S⁻¹(Θ) Θ̇d − c1 z1
    CORRECTED = "corrected"  #: α = S⁻¹(Θ) (Θ̇d − c1 z1)


_CORRECTED = enum_code(AfterTs.CORRECTED)


def _after_ts(value) -> AfterTs:
    return enum_member(AfterTs, value, "after_ts")


@law(euler_singular=True)
@dataclass(frozen=True, eq=False)
class PaperPPT:
    """Prescribed-time backstepping attitude law of the seed paper, eqs. (17) and (21).

    Parameters
    ----------
    ts : float
        Prescribed settling time in s (measured from t0 = 0).
    eta1, eta2 : float
        Prescribed-time gains of the virtual and torque laws (dimensionless).
    c1, c2 : float
        Backstepping gains used after ts (1/s).
    after_ts : AfterTs or str
        The after-ts virtual law: as printed in eq. (17), or corrected.
    inertia : array_like, shape (3,) or (3, 3)
        The controller's model of J in kg·m² (may differ from the plant's);
        default the plant's (see :func:`~prescribed.from_plant`).

    Notes
    -----
    Defaults are the Section IV values: ts = 6 s, η1 = 1.76, η2 = 2.32,
    c1 = c2 = 5, and J the plant's (diag(0.039, 0.039, 0.071) kg·m² by default).
    """

    ts: float = 6.0
    # tune ranges (prescribed tune): Section IV's hand-set values, a decade each way
    eta1: float = field(default=1.76, metadata={"tune": (0.176, 17.6, "log")})
    eta2: float = field(default=2.32, metadata={"tune": (0.232, 23.2, "log")})
    c1: float = field(default=5.0, metadata={"tune": (0.5, 50.0, "log")})
    c2: float = field(default=5.0, metadata={"tune": (0.5, 50.0, "log")})
    after_ts: AfterTs = AfterTs.AS_PRINTED
    inertia: ArrayField = from_plant("inertia")

    def __post_init__(self) -> None:
        freeze_fields(self, positive=("ts", "eta1", "eta2", "c1", "c2"))
        object.__setattr__(self, "after_ts", _after_ts(self.after_ts))

    @staticmethod
    def torque(
        t: float, x: np.ndarray, ref: np.ndarray, p: Any, memory: np.ndarray, tau: np.ndarray
    ) -> None:
        """Eqs. (17) and (21), written into ``tau`` (N·m)."""
        backstepping_torque(
            t, x, ref, p.ts, p.eta1, p.eta2, p.c1, p.c2, p.after_ts == _CORRECTED, p.inertia, tau
        )


@jit(inline="always")
def _axis_terms(t, z, z_dot, ref_rate, ref_accel, ts, eta1, c1, corrected):
    """One axis of eq. (17) written as α = S⁻¹ v + w: returns (v, v̇, w, ẇ)."""
    if t < ts:
        gain = 1.0 / (ts - t)
        e = np.exp(-z)
        v = -eta1 * (1.0 - e) * gain + ref_rate
        v_dot = -eta1 * e * z_dot * gain - eta1 * (1.0 - e) * gain * gain + ref_accel
        return v, v_dot, 0.0, 0.0
    if corrected:
        return ref_rate - c1 * z, ref_accel - c1 * z_dot, 0.0, 0.0
    return ref_rate, ref_accel, -c1 * z, -c1 * z_dot


@jit(inline="always")
def virtual_control(t, x, ref, ts, eta1, c1, corrected):
    """Virtual law α of eq. (17) and its exact time derivative α̇.

    Parameters
    ----------
    t : float
        Time in s.
    x : ndarray, shape (6,)
        State (φ, θ, ψ, p, q, r) in rad and rad/s.
    ref : ndarray, shape (9,)
        Θd, Θ̇d, Θ̈d (rad, rad/s, rad/s²).
    ts, eta1, c1 : float
        Prescribed time (s), η1, c1 (1/s).
    corrected : bool
        The corrected after-ts branch (else as printed).

    Returns
    -------
    tuple of 6 floats
        (α, α̇) in rad/s and rad/s².
    """
    phi, theta = x[0], x[1]
    s = rate_matrix_entries(phi, theta)
    att_dot = matvec3(s, x[3], x[4], x[5])  # Θ̇ = S(Θ) ω, eq. (1)
    z = (x[0] - ref[0], x[1] - ref[1], x[2] - ref[2])
    z_dot = (att_dot[0] - ref[3], att_dot[1] - ref[4], att_dot[2] - ref[5])
    v0, vd0, w0, wd0 = _axis_terms(t, z[0], z_dot[0], ref[3], ref[6], ts, eta1, c1, corrected)
    v1, vd1, w1, wd1 = _axis_terms(t, z[1], z_dot[1], ref[4], ref[7], ts, eta1, c1, corrected)
    v2, vd2, w2, wd2 = _axis_terms(t, z[2], z_dot[2], ref[5], ref[8], ts, eta1, c1, corrected)
    v, v_dot, w, w_dot = (v0, v1, v2), (vd0, vd1, vd2), (w0, w1, w2), (wd0, wd1, wd2)
    s_inv = rate_matrix_inverse_entries(phi, theta)
    s_inv_dot = rate_matrix_inverse_dot_entries(phi, theta, att_dot[0], att_dot[1])
    a = matvec3(s_inv, v[0], v[1], v[2])
    b = matvec3(s_inv_dot, v[0], v[1], v[2])
    c = matvec3(s_inv, v_dot[0], v_dot[1], v_dot[2])
    return (
        a[0] + w[0],
        a[1] + w[1],
        a[2] + w[2],
        b[0] + c[0] + w_dot[0],
        b[1] + c[1] + w_dot[1],
        b[2] + c[2] + w_dot[2],
    )


@jit(inline="always")
def _damping(t, z2, ts, eta2, c2):
    """The z2 feedback term of eq. (21) for one axis (rad/s²)."""
    if t < ts:
        return eta2 * (1.0 - np.exp(-z2)) / (ts - t)
    return (c2 + 1.0) * z2


@jit(inline="always")
def backstepping_torque(t, x, ref, ts, eta1, eta2, c1, c2, corrected, inertia, tau):
    """Torque law of eq. (21) into ``tau`` (shape (3,), N·m); ``inertia`` is 3×3 (kg·m²).

    With ts = −∞ this is the constant-gain after-ts law at all times.
    """
    a0, a1, a2, ad0, ad1, ad2 = virtual_control(t, x, ref, ts, eta1, c1, corrected)
    s = rate_matrix_entries(x[0], x[1])
    st_z1 = mat_t_vec3(s, x[0] - ref[0], x[1] - ref[1], x[2] - ref[2])
    u0 = ad0 - st_z1[0] - _damping(t, x[3] - a0, ts, eta2, c2)
    u1 = ad1 - st_z1[1] - _damping(t, x[4] - a1, ts, eta2, c2)
    u2 = ad2 - st_z1[2] - _damping(t, x[5] - a2, ts, eta2, c2)
    J = entries(inertia)
    g = gyroscopic_torque(J, x[3], x[4], x[5])
    ju = matvec3(J, u0, u1, u2)
    for i in range(3):
        tau[i] = g[i] + ju[i]
