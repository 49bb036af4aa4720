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
from dataclasses import dataclass
from typing import ClassVar

import numpy as np

from .._checks import freeze_fields
from .._jit import jit
from ..model.attitude import (
    gyroscopic_torque,
    mat_t_vec3,
    matvec3,
    rate_matrix_entries,
    rate_matrix_inverse_dot_entries,
    rate_matrix_inverse_entries,
)
from ..model.plant import PAPER_INERTIA

PAPER_PPT_ID = 1

# Layout of the packed parameters.
K_TS, K_ETA1, K_ETA2, K_C1, K_C2, K_CORRECTED = 0, 1, 2, 3, 4, 5
K_INERTIA = 6  # 9 row-major entries of the controller's model of J
PAPER_PPT_SIZE = 15


class AfterTs(enum.Enum):
    """Which after-ts virtual law (17) to use."""

    AS_PRINTED = "as-printed"  #: α = S⁻¹(Θ) Θ̇d − c1 z1
    CORRECTED = "corrected"  #: α = S⁻¹(Θ) (Θ̇d − c1 z1)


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
    after_ts : AfterTs
        The after-ts virtual law: as printed in eq. (17), or corrected.
    inertia : array_like, shape (3,) or (3, 3)
        The controller's model of J in kg·m² (may differ from the plant's).

    Notes
    -----
    Defaults are the Section IV values: ts = 6 s, η1 = 1.76, η2 = 2.32,
    c1 = c2 = 5, J = diag(0.039, 0.039, 0.071) kg·m².
    """

    ts: float = 6.0
    eta1: float = 1.76
    eta2: float = 2.32
    c1: float = 5.0
    c2: float = 5.0
    after_ts: AfterTs = AfterTs.AS_PRINTED
    inertia: np.ndarray = PAPER_INERTIA

    law_id: ClassVar[int] = PAPER_PPT_ID
    memory_size: ClassVar[int] = 0

    def __post_init__(self):
        freeze_fields(self, positive=("ts", "eta1", "eta2", "c1", "c2"))
        if not isinstance(self.after_ts, AfterTs):
            raise TypeError(f"after_ts must be an AfterTs, got {self.after_ts!r}")

    @property
    def deadline(self) -> float:
        """The prescribed time ts in s, used by the metrics."""
        return self.ts

    def packed(self) -> np.ndarray:
        """Flat parameter vector for the compiled law, shape (PAPER_PPT_SIZE,)."""
        out = np.empty(PAPER_PPT_SIZE)
        out[K_TS], out[K_ETA1], out[K_ETA2] = self.ts, self.eta1, self.eta2
        out[K_C1], out[K_C2] = self.c1, self.c2
        out[K_CORRECTED] = 1.0 if self.after_ts is AfterTs.CORRECTED else 0.0
        out[K_INERTIA : K_INERTIA + 9] = self.inertia.ravel()
        return out


@jit(inline="always")
def _axis_terms(t, z, z_dot, ref_rate, ref_accel, p):
    """One axis of eq. (17) written as α = S⁻¹ v + w: returns (v, v̇, w, ẇ)."""
    ts = p[K_TS]
    if t < ts:
        gain = 1.0 / (ts - t)
        eta1 = p[K_ETA1]
        e = np.exp(-z)
        v = -eta1 * (1.0 - e) * gain + ref_rate
        v_dot = -eta1 * e * z_dot * gain - eta1 * (1.0 - e) * gain * gain + ref_accel
        return v, v_dot, 0.0, 0.0
    c1 = p[K_C1]
    if p[K_CORRECTED] != 0.0:
        return ref_rate - c1 * z, ref_accel - c1 * z_dot, 0.0, 0.0
    return ref_rate, ref_accel, -c1 * z, -c1 * z_dot


@jit(inline="always")
def virtual_control(t, x, ref, p):
    """Virtual law α of eq. (17) and its exact time derivative α̇.

    Parameters
    ----------
    t : float
        Time in s.
    x : ndarray, shape (6,)
        State (φ, θ, ψ, p, q, r) in rad and rad/s.
    ref : ndarray, shape (9,)
        Θd, Θ̇d, Θ̈d (rad, rad/s, rad/s²).
    p : ndarray, shape (PAPER_PPT_SIZE,)
        Packed parameters, see :meth:`PaperPPT.packed`.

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
    v0, vd0, w0, wd0 = _axis_terms(t, z[0], z_dot[0], ref[3], ref[6], p)
    v1, vd1, w1, wd1 = _axis_terms(t, z[1], z_dot[1], ref[4], ref[7], p)
    v2, vd2, w2, wd2 = _axis_terms(t, z[2], z_dot[2], ref[5], ref[8], p)
    v, v_dot, w, w_dot = (v0, v1, v2), (vd0, vd1, vd2), (w0, w1, w2), (wd0, wd1, wd2)
    s_inv = rate_matrix_inverse_entries(phi, theta)
    s_inv_dot = rate_matrix_inverse_dot_entries(phi, theta, att_dot[0], att_dot[1])
    a = matvec3(s_inv, v[0], v[1], v[2])
    b = matvec3(s_inv_dot, v[0], v[1], v[2])
    c = matvec3(s_inv, v_dot[0], v_dot[1], v_dot[2])
    return (
        a[0] + w[0], a[1] + w[1], a[2] + w[2],
        b[0] + c[0] + w_dot[0], b[1] + c[1] + w_dot[1], b[2] + c[2] + w_dot[2],
    )  # fmt: skip


@jit(inline="always")
def _damping(t, z2, p):
    """The z2 feedback term of eq. (21) for one axis (rad/s²)."""
    ts = p[K_TS]
    if t < ts:
        return p[K_ETA2] * (1.0 - np.exp(-z2)) / (ts - t)
    return (p[K_C2] + 1.0) * z2


@jit(inline="always")
def torque(t, x, ref, p, memory, tau):
    """Torque law of eq. (21), written into ``tau`` (shape (3,), N·m).

    Arguments as in :func:`virtual_control`; ``memory`` is unused (the law is
    static).
    """
    a0, a1, a2, ad0, ad1, ad2 = virtual_control(t, x, ref, p)
    alpha = (a0, a1, a2)
    alpha_dot = (ad0, ad1, ad2)
    s = rate_matrix_entries(x[0], x[1])
    st_z1 = mat_t_vec3(s, x[0] - ref[0], x[1] - ref[1], x[2] - ref[2])
    u0 = alpha_dot[0] - st_z1[0] - _damping(t, x[3] - alpha[0], p)
    u1 = alpha_dot[1] - st_z1[1] - _damping(t, x[4] - alpha[1], p)
    u2 = alpha_dot[2] - st_z1[2] - _damping(t, x[5] - alpha[2], p)
    J = p[K_INERTIA : K_INERTIA + 9]
    g = gyroscopic_torque(J, x[3], x[4], x[5])
    ju = matvec3(J, u0, u1, u2)
    for i in range(3):
        tau[i] = g[i] + ju[i]
