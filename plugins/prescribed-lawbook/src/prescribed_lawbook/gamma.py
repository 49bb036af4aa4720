"""Predefined-time cascade on the γ class of Aldana-López et al. (2019).

Source. R. Aldana-López, D. Gómez-Gutiérrez, E. Jiménez-Rodríguez,
J. D. Sánchez-Torres, M. Defoort, "Enhancing the settling time estimation of
a class of fixed-time stable systems", International Journal of Robust and
Nonlinear Control 29(12):4135–4148, 2019, doi:10.1002/rnc.4600 (preprint
arXiv:1809.07012). Its Lyapunov setting is the one of E. Jiménez-Rodríguez,
A. J. Muñoz-Vázquez, J. D. Sánchez-Torres, M. Defoort, A. G. Loukianov,
"A Lyapunov-like characterization of predefined-time stability", IEEE
Transactions on Automatic Control, 2020 (preprint arXiv:1910.14604; volume
and pages not verified here).

The scalar system. For α, β, p, q, k > 0 with kp < 1 < kq the origin of

    ẋ = −(γ/T_c) (α|x|^p + β|x|^q)^k sign(x)                      (1)

is fixed-time stable, and with

    γ = Γ(m_p) Γ(m_q) / (α^k Γ(k) (q − p)) · (α/β)^(m_p),
    m_p = (1 − kp)/(q − p),   m_q = (kq − 1)/(q − p)              (2)

its settling time from x(0) = x0 is

    T(x0) = (γ/T_c)^(−1) ∫₀^|x0| dx / (α x^p + β x^q)^k  <  T_c,

increasing in |x0| with limit T_c: T_c is the *least* bound uniform in x0
and is set directly by the designer (the paper's predefined-time result;
its theorem and equation numbers were not checked against the published
version here). (2) follows from the substitution x^(q−p) = (α/β) u, which
turns the integral to ∞ into the Beta integral ∫₀^∞ u^(m_p−1) (1 + u)^(−k) du
= Γ(m_p) Γ(m_q)/Γ(k) (m_p + m_q = k). For k = 1 it is the least bound of
Polyakov's class that :func:`prescribed.control.settling.least_fixed_time_bound`
computes, times 1/T_c.

The law. Per Euler axis two blocks (1) are cascaded, as the package's
built-in cascades are (``prescribed.control.common.cascade_acceleration``)::

    Φ_T(x) = (γ/T) (α|x|^p + β|x|^q)^k sign(x)
    z      = ė + Φ_T1(e),       ż = −Φ_T2(z)
    v      = Θ̈d − Φ′_T1(e) ė − Φ_T2(z)
    Φ′_T(x) = (γ/T) k (α|x|^p + β|x|^q)^(k−1) (α p |x|^(p−1) + β q |x|^(q−1))

and τ = ω×Jω + J S⁻¹(Θ)(v − Ṡω) gives Θ̈ = v for an exact inertia model.
With no disturbance, an exact model and ε → 0, z reaches 0 before T2 and
then e before T1, from any initial state: the settling time is below
T1 + T2 (:attr:`GammaPredefined.settling_bound`). Φ′ is infinite at e = 0
when kp < 1; it is evaluated at |e| + ε.

Bounded torque on the surface: kp ≥ 1/2. On z = 0, ë = Φ(e) Φ′(e), which
grows like |e|^(2kp − 1) as e → 0: bounded only for kp ≥ 1/2. The law
accepts 1/2 ≤ kp < 1 < kq.

Defaults (not from the paper, whose simulation gains were not checked
here): T1 = 3 s and T2 = 1 s, the built-in ``predefined-time`` law's, so
that both promise 4 s; α = β = 1; p = 1/2, q = 1, k = 3/2, so kp = 3/4
(ë continuous on the surface), kq = 3/2, and γ = Γ(1/2) Γ(1)/(Γ(3/2)/2)
= 4 exactly; ε = 1e-3 rad, the built-in cascades' regulariser. q = 3/2
(kq = 9/4) settles as well but its torque grows fast with the error: from
|e| = 1.2 rad and |ω| = 2 rad/s it asked for 43 N·m where q = 1 asks for
10 N·m (paper's vehicle, 1 kHz).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
import prescribed as ps
from numba import njit
from prescribed.control.common import axis_torque, cascade_acceleration

from ._fields import freeze_inertia, positive


def gamma_constant(alpha: float, beta: float, p: float, q: float, k: float) -> float:
    """γ of eq. (2): the least settling-time bound of ẋ = −(α|x|^p + β|x|^q)^k sign x, s.

    Parameters
    ----------
    alpha, beta : float
        Gains, > 0.
    p, q, k : float
        Exponents, > 0, with kp < 1 < kq.

    Returns
    -------
    float
        ∫₀^∞ dx / (α x^p + β x^q)^k, s (for x in rad).
    """
    if not (alpha > 0.0 and beta > 0.0 and p > 0.0 and q > 0.0 and k > 0.0):
        raise ValueError(f"alpha, beta, p, q, k must be > 0, got {alpha}, {beta}, {p}, {q}, {k}")
    if not k * p < 1.0 < k * q:
        raise ValueError(f"the exponents must satisfy kp < 1 < kq, got kp={k * p}, kq={k * q}")
    m_p = (1.0 - k * p) / (q - p)
    m_q = (k * q - 1.0) / (q - p)
    return (
        math.gamma(m_p)
        * math.gamma(m_q)
        / (alpha**k * math.gamma(k) * (q - p))
        * (alpha / beta) ** m_p
    )


@ps.law(euler_singular=True)
@dataclass(frozen=True, eq=False)
class GammaPredefined:
    """Predefined-time cascade on Φ = (γ/T)(α|x|^p + β|x|^q)^k sign x (Aldana-López et al. 2019).

    Parameters
    ----------
    t1, t2 : float
        Predefined times of the attitude and rate stages, s; the settling time
        is below t1 + t2 (nominal plant, no disturbance).
    alpha, beta : float
        Gains of |x|^p and |x|^q (units making α|x|^p dimensionless in rad).
    p, q, k : float
        Exponents, with 1/2 ≤ kp < 1 < kq.
    epsilon : float
        Regulariser of Φ′ at e = 0, rad.
    inertia : the controller's model of J, kg·m²; default the plant's.

    Attributes
    ----------
    gamma : float
        γ of eq. (2), s (derived; not a parameter).
    """

    # tune ranges (prescribed tune): the stage times within the suite's 6 s deadline
    t1: float = field(default=3.0, metadata={"tune": (0.5, 4.0, "log")})
    t2: float = field(default=1.0, metadata={"tune": (0.2, 2.0, "log")})
    # the gains of |x|^p and |x|^q, a decade each way
    alpha: float = field(default=1.0, metadata={"tune": (0.1, 10.0, "log")})
    beta: float = field(default=1.0, metadata={"tune": (0.1, 10.0, "log")})
    p: float = 0.5
    q: float = 1.0
    k: float = 1.5
    epsilon: float = 1e-3
    inertia: np.ndarray = ps.from_plant("inertia")
    gamma: float = field(init=False, repr=False)

    def __post_init__(self) -> None:
        positive(self, "t1", "t2", "alpha", "beta", "p", "q", "k", "epsilon")
        freeze_inertia(self)
        if self.k * self.p < 0.5:
            raise ValueError(
                f"k·p must be ≥ 1/2, got {self.k * self.p}: on the surface z = 0 "
                "the ideal torque grows like |e|^(2kp − 1), unbounded for kp < 1/2"
            )
        object.__setattr__(
            self, "gamma", gamma_constant(self.alpha, self.beta, self.p, self.q, self.k)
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
def shaping(x, t_c, gamma, alpha, beta, pw, qw, kw):
    """Φ_T(x) of eq. (1), x/s for x in rad."""
    a = np.abs(x)
    return gamma / t_c * (alpha * a**pw + beta * a**qw) ** kw * np.sign(x)


@njit(inline="always", error_model="numpy")
def shaping_slope(x, t_c, gamma, alpha, beta, pw, qw, kw):
    """dΦ_T/dx, 1/s, at |x| (the caller adds ε where Φ′ is infinite)."""
    a = np.abs(x)
    inner = alpha * a**pw + beta * a**qw
    return (
        gamma
        / t_c
        * kw
        * inner ** (kw - 1.0)
        * (alpha * pw * a ** (pw - 1.0) + beta * qw * a ** (qw - 1.0))
    )


@njit(inline="always", error_model="numpy")
def _axis(t, e, e_dot, accel_ref, p):
    g, al, be, pw, qw, kw = p.gamma, p.alpha, p.beta, p.p, p.q, p.k
    slope = shaping_slope(np.abs(e) + p.epsilon, p.t1, g, al, be, pw, qw, kw)
    z = e_dot + shaping(e, p.t1, g, al, be, pw, qw, kw)
    return cascade_acceleration(accel_ref, e_dot, slope, shaping(z, p.t2, g, al, be, pw, qw, kw))
