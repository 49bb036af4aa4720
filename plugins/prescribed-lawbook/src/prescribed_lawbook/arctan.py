"""Predefined-time cascade whose stages settle at a closed-form time: the arctan class.

The scalar system. For 0 < p < 1 and T_c > 0,

    ẋ = −(π/(2 p T_c)) (1 + |x|^(2p)) sig(x)^(1−p),   sig(x)^r = |x|^r sign(x),   (1)

settles from x(0) = x0 at exactly

    T(x0) = (2 T_c/π) arctan(|x0|^p)  <  T_c                                      (2)

(substitute u = |x|^p: du/dt = −(π/(2 T_c)) (1 + u²)), so T_c is the least
bound uniform in x0, approached as |x0| → ∞. (1) is the case k = 1,
α = β = 1, exponents 1 − p and 1 + p of the class of
:mod:`prescribed_lawbook.gamma`, whose constant γ is then Γ(1/2)²/(2p) = π/(2p).

Sources. Systems of the form ẋ = −(1/T_c) Ψ(x) with ∫₀^∞ dx/Ψ(x) = 1 are
predefined-time stable with least bound T_c; this is the setting of
E. Jiménez-Rodríguez, A. J. Muñoz-Vázquez, J. D. Sánchez-Torres, M. Defoort,
A. G. Loukianov, "A Lyapunov-like characterization of predefined-time
stability", IEEE Transactions on Automatic Control, 2020 (preprint
arXiv:1910.14604), and of R. Aldana-López, D. Gómez-Gutiérrez,
E. Jiménez-Rodríguez, J. D. Sánchez-Torres, M. Defoort, "Generating new
classes of fixed-time stable systems with predefined upper bound for the
settling time", International Journal of Control, 2021,
doi:10.1080/00207179.2021.1936190 (preprint arXiv:1901.02782). Which
paper first printed this particular Ψ, and under which equation number, was
not verified here; (2) is derived above and checked by the tests.

What differs from the built-in ``predefined-time`` law (Sánchez-Torres et
al. 2018, Ψ = exp(|x|^p) sig(x)^(1−p)/p): both blocks grow like |x|^(1−p)
near 0, but this one grows like |x|^(1+p) for large |x| instead of
exponentially, so the torque from large errors is much smaller, and each
stage's settling time is known exactly, eq. (2), not only bounded.

The law, per Euler axis (``prescribed.control.common.cascade_acceleration``)::

    Φ_T(x)  = (π/(2 p T)) (1 + |x|^(2p)) sig(x)^(1−p)
    z       = ė + Φ_T1(e),       ż = −Φ_T2(z)
    v       = Θ̈d − Φ′_T1(e) ė − Φ_T2(z)
    Φ′_T(x) = (π/(2 p T)) ((1 − p) |x|^(−p) + (1 + p) |x|^p)

τ = ω×Jω + J S⁻¹(Θ)(v − Ṡω). With an exact model, no disturbance and
ε → 0: z(t) = 0 from t = (2 T2/π) arctan(|z(0)|^p) on, then e reaches 0
within T1 more; from a state with z(0) = 0, e reaches 0 at exactly
(2 T1/π) arctan(|e(0)|^p). |x|^(−p) in Φ′ is evaluated as (|x| + ε)^(−p).

Bounded torque on the surface: p ≤ 1/2. On z = 0, ë = Φ(e) Φ′(e) ≈
(π/(2pT1))² (1 − p) |e|^(1−2p) as e → 0: bounded only for p ≤ 1/2. The law
accepts 0 < p ≤ 1/2.

Defaults (chosen here, not a paper's): T1 = 3 s, T2 = 1 s, p = 1/2 and
ε = 1e-3 rad, those of the built-in ``predefined-time`` law, so that the two
differ only in Ψ.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
import prescribed as ps
from numba import njit
from prescribed.control.common import axis_torque, cascade_acceleration

from ._fields import freeze_inertia, positive


def stage_settling_time(x0: float, t_c: float, p: float) -> float:
    """Eq. (2): the time at which (1) reaches 0 from x0, s."""
    return 2.0 * t_c / math.pi * math.atan(abs(x0) ** p)


@ps.law(euler_singular=True)
@dataclass(frozen=True, eq=False)
class ArctanPredefined:
    """Predefined-time cascade on Φ = (π/(2pT))(1 + |x|^(2p)) sig(x)^(1−p).

    Parameters
    ----------
    t1, t2 : float
        Predefined times of the attitude and rate stages, s; the settling time
        is below t1 + t2 (nominal plant, no disturbance).
    p : float
        Exponent in (0, 1/2] (p > 1/2 makes the ideal torque unbounded on z = 0).
    epsilon : float
        Regulariser of |e|^(−p) in Φ′, rad.
    inertia : the controller's model of J, kg·m²; default the plant's.
    """

    # tune ranges (prescribed tune): the stage times within the suite's 6 s deadline
    t1: float = field(default=3.0, metadata={"tune": (0.5, 4.0, "log")})
    t2: float = field(default=1.0, metadata={"tune": (0.2, 2.0, "log")})
    p: float = field(default=0.5, metadata={"tune": (0.1, 0.5, "linear")})
    epsilon: float = 1e-3
    inertia: np.ndarray = ps.from_plant("inertia")

    def __post_init__(self) -> None:
        positive(self, "t1", "t2", "p", "epsilon")
        freeze_inertia(self)
        if self.p > 0.5:
            raise ValueError(
                f"p must be in (0, 1/2], got p={self.p}: on the surface z = 0 the "
                "ideal torque grows like |e|^(1 − 2p), unbounded for p > 1/2"
            )

    @property
    def settling_bound(self) -> float:
        """t1 + t2, s: the bound on the settling time (nominal plant, no disturbance, ε → 0)."""
        return self.t1 + self.t2

    @staticmethod
    def torque(t, x, ref, p, memory, tau):
        """Predefined-time torque (N·m) into ``tau``."""
        axis_torque(t, x, ref, p, _axis, tau)


@njit(inline="always", error_model="numpy")
def shaping(x, t_c, pw):
    """Φ_T(x) of eq. (1), rad/s for x in rad."""
    a = np.abs(x)
    return np.pi / (2.0 * pw * t_c) * (1.0 + a ** (2.0 * pw)) * a ** (1.0 - pw) * np.sign(x)


@njit(inline="always", error_model="numpy")
def shaping_slope(x, t_c, pw, epsilon):
    """dΦ_T/dx, 1/s, with |x|^(−p) evaluated as (|x| + ε)^(−p)."""
    a = np.abs(x)
    return np.pi / (2.0 * pw * t_c) * ((1.0 - pw) * (a + epsilon) ** (-pw) + (1.0 + pw) * a**pw)


@njit(inline="always", error_model="numpy")
def _axis(t, e, e_dot, accel_ref, p):
    z = e_dot + shaping(e, p.t1, p.p)
    return cascade_acceleration(
        accel_ref, e_dot, shaping_slope(e, p.t1, p.p, p.epsilon), shaping(z, p.t2, p.p)
    )
