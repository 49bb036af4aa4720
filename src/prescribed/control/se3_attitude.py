"""Lee's geometric attitude law on SO(3), as RotorPy's ``SE3Control`` computes its moment.

With R = R(Θ) and R_d = R(Θd) (ZYX Euler, body to world,
:func:`prescribed.model.attitude.rotation_matrix`)::

    e_R = ½ vee(R_dᵀ R − Rᵀ R_d),   e_ω = ω − ω_des
    τ = J (−k_R e_R − k_ω e_ω) + ω × J ω

(Lee, Leok and McClamroch 2010, eq. (16) without the Ω_d feedforward terms, as in
RotorPy 3.0.0's ``rotorpy/controllers/quadrotor_control.py``). ``rate_feedforward``
chooses ω_des: ``"yaw-only"`` is RotorPy's ω_des = (0, 0, ψ̇d) in body axes;
``"full"`` is Lee's e_ω = ω − Rᵀ R_d ω_d with ω_d = S(Θd)⁻¹ Θ̇d the body rate of
the desired frame (S of eq. (2); singular where |θd| = π/2). Θ̈d is not used.
The law reads the attitude through R, so it is defined at every attitude.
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
from ..model.attitude import matvec3, rate_matrix_inverse_entries
from .law import law


class RateFeedforward(enum.Enum):
    """Which desired body rate the law damps towards."""

    YAW_ONLY = "yaw-only"  #: (0, 0, ψ̇d), RotorPy's
    FULL = "full"  #: Rᵀ R_d S(Θd)⁻¹ Θ̇d, Lee's


_FULL = enum_code(RateFeedforward.FULL)


@jit(inline="always")
def rotation_entries_euler(phi, theta, psi):
    """R = Rz(ψ) Ry(θ) Rx(φ), row-major 9-tuple."""
    cf, sf = np.cos(phi), np.sin(phi)
    ct, st = np.cos(theta), np.sin(theta)
    cp, sp = np.cos(psi), np.sin(psi)
    # fmt: off
    return (cp * ct, cp * st * sf - sp * cf, cp * st * cf + sp * sf,
            sp * ct, sp * st * sf + cp * cf, sp * st * cf - cp * sf,
            -st, ct * sf, ct * cf)
    # fmt: on


@jit(inline="always")
def _rt_rd(r, rd, i, j):
    """(Rᵀ R_d)_ij of row-major 9-tuples."""
    return r[i] * rd[j] + r[3 + i] * rd[3 + j] + r[6 + i] * rd[6 + j]


@law
@dataclass(frozen=True, eq=False)
class SE3Attitude:
    """Lee's geometric attitude law (see the module docstring).

    Parameters
    ----------
    kp_att : float
        k_R, 1/s²; RotorPy's default 310 (its Crazyflie ``quad_params``).
    kd_att : float
        k_ω, 1/s; RotorPy's default 57.
    rate_feedforward : RateFeedforward or str
        ``"yaw-only"`` (RotorPy's, default) or ``"full"``.
    inertia : array_like
        The controller's model of J, kg·m²; default the plant's.
    """

    # tune ranges (prescribed tune): a decade each way about RotorPy's Crazyflie gains
    kp_att: float = field(default=310.0, metadata={"tune": (31.0, 3100.0, "log")})
    kd_att: float = field(default=57.0, metadata={"tune": (5.7, 570.0, "log")})
    rate_feedforward: RateFeedforward = RateFeedforward.YAW_ONLY
    inertia: ArrayField = from_plant("inertia")

    def __post_init__(self) -> None:
        freeze_fields(self, positive=("kp_att", "kd_att"))
        object.__setattr__(
            self,
            "rate_feedforward",
            enum_member(RateFeedforward, self.rate_feedforward, "rate_feedforward"),
        )

    @staticmethod
    def torque(
        t: float, x: np.ndarray, ref: np.ndarray, p: Any, memory: np.ndarray, tau: np.ndarray
    ) -> None:
        """τ of the module docstring into ``tau`` (N·m)."""
        r = rotation_entries_euler(x[0], x[1], x[2])
        rd = rotation_entries_euler(ref[0], ref[1], ref[2])
        # e_R = ½ vee(R_dᵀR − RᵀR_d); (R_dᵀR)_ij = (RᵀR_d)_ji
        e0 = 0.5 * (_rt_rd(r, rd, 1, 2) - _rt_rd(r, rd, 2, 1))
        e1 = 0.5 * (_rt_rd(r, rd, 2, 0) - _rt_rd(r, rd, 0, 2))
        e2 = 0.5 * (_rt_rd(r, rd, 0, 1) - _rt_rd(r, rd, 1, 0))
        if p.rate_feedforward == _FULL:
            w0, w1, w2 = matvec3(
                rate_matrix_inverse_entries(ref[0], ref[1]), ref[3], ref[4], ref[5]
            )
            d0 = _rt_rd(r, rd, 0, 0) * w0 + _rt_rd(r, rd, 0, 1) * w1 + _rt_rd(r, rd, 0, 2) * w2
            d1 = _rt_rd(r, rd, 1, 0) * w0 + _rt_rd(r, rd, 1, 1) * w1 + _rt_rd(r, rd, 1, 2) * w2
            d2 = _rt_rd(r, rd, 2, 0) * w0 + _rt_rd(r, rd, 2, 1) * w1 + _rt_rd(r, rd, 2, 2) * w2
        else:
            d0, d1, d2 = 0.0, 0.0, ref[5]
        a0 = -p.kp_att * e0 - p.kd_att * (x[3] - d0)
        a1 = -p.kp_att * e1 - p.kd_att * (x[4] - d1)
        a2 = -p.kp_att * e2 - p.kd_att * (x[5] - d2)
        J = p.inertia
        wx, wy, wz = x[3], x[4], x[5]
        h0 = J[0, 0] * wx + J[0, 1] * wy + J[0, 2] * wz
        h1 = J[1, 0] * wx + J[1, 1] * wy + J[1, 2] * wz
        h2 = J[2, 0] * wx + J[2, 1] * wy + J[2, 2] * wz
        tau[0] = J[0, 0] * a0 + J[0, 1] * a1 + J[0, 2] * a2 + (wy * h2 - wz * h1)
        tau[1] = J[1, 0] * a0 + J[1, 1] * a1 + J[1, 2] * a2 + (wz * h0 - wx * h2)
        tau[2] = J[2, 0] * a0 + J[2, 1] * a1 + J[2, 2] * a2 + (wx * h1 - wy * h0)
