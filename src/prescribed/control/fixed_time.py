"""Fixed-time cascade: a singular fixed-time terminal sliding surface with Polyakov's reaching law.

First-order building block (A. Polyakov, "Nonlinear feedback design for
fixed-time stabilization of linear control systems", IEEE Trans. Automatic
Control 57(8):2106–2110, 2012, doi:10.1109/TAC.2011.2179869):
ẋ = −α sig(x)^p − β sig(x)^q with 0 < p < 1 < q reaches 0 from any x(0).

Per axis the law cascades two such blocks (``common.cascade_acceleration``)::

    φ(e) = α1 sig(e)^p + β1 sig(e)^q            ė is asked to be −φ(e)
    z    = ė + φ(e),   ż = −α2 sig(z)^p − β2 sig(z)^q
    v    = Θ̈d − φ′(e) ė − α2 sig(z)^p − β2 sig(z)^q

What this is. z = ė + α1 sig(e)^p + β1 sig(e)^q is the fixed-time terminal
sliding surface, the two-power extension of the fast terminal sliding mode
s = ė + αe + β sig(e)^γ of X. Yu and Z. Man ("Fast terminal sliding-mode
control design for nonlinear dynamical systems", IEEE Trans. Circuits and
Systems I 49(2):261–264, 2002), driven to zero by Polyakov's fixed-time
reaching law without a switching term. It is the *singular* form: ż contains
φ′(e) ė = (α1 p |e|^(p−1) + β1 q |e|^(q−1)) ė, infinite where e = 0 and ė ≠ 0.
It is not the non-singular surface of Z. Zuo ("Non-singular fixed-time
terminal sliding mode control of non-linear systems", IET Control Theory &
Applications 9(4):545–552, 2015; the same author's "Nonsingular fixed-time
consensus tracking for second-order multi-agent networks", Automatica
54:305–309, 2015), which removes that singularity by construction. Here it is
patched instead: |e|^(p−1) in φ′ is evaluated as (|e| + ε)^(p−1).

Bounded torque on the surface: p ≥ 1/2. On z = 0 the error slides with
ė = −φ(e), so ë = φ(e) φ′(e) ≈ α1² p |e|^(2p−1) as e → 0: bounded for
p ≥ 1/2 (at p = 1/2 bounded but discontinuous: a jump of α1² across
e = 0), unbounded for p < 1/2, where the sampled torque's chattering grows as
the control period shrinks. The law accepts 1/2 ≤ p < 1 < q. Off the surface
(e crossing 0 with z ≠ 0) φ′ ė is unbounded for every p < 1; ε caps it.

Settling-time bounds. With an exact inertia model, no disturbance and ε → 0
the error dynamics per axis are this cascade of two scalar fixed-time
systems; z settles within T2 and then e within T1, whatever the initial
state. Two values of each T_i are reported (see :mod:`.settling`):
:attr:`FixedTime.settling_bound` is Polyakov's estimate
Σ 1/(α_i(1 − p)) + 1/(β_i(q − 1)) (4.58 s for the defaults), and
:attr:`FixedTime.tight_settling_bound` the sum of the stages' least bounds of
R. Aldana-López, D. Gómez-Gutiérrez, E. Jiménez-Rodríguez, J. D. Sánchez-Torres,
M. Defoort ("Enhancing the settling time estimation of a class of fixed-time
stable systems", Int. J. Robust and Nonlinear Control 29(12):4135–4148, 2019,
doi:10.1002/rnc.4600), 3.445 s for the defaults. Each stage's bound is the
least one for that stage; their sum bounds the cascade but is not attained by
it. Neither says anything about runs with a disturbance or a wrong inertia.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from .._checks import ArrayField, freeze_fields
from .._from_plant import from_plant
from .._jit import jit
from .common import axis_torque, cascade_acceleration, sig
from .law import law
from .settling import least_fixed_time_bound, polyakov_bound


@law(euler_singular=True)
@dataclass(frozen=True, eq=False)
class FixedTime:
    """Fixed-time cascade law.

    Parameters
    ----------
    alpha1, beta1 : float
        Gains of the attitude stage, rad^(1−p)/s and rad^(1−q)/s.
    alpha2, beta2 : float
        Gains of the rate stage, (rad/s)^(1−p)/s and (rad/s)^(1−q)/s.
    p, q : float
        Exponents, 1/2 ≤ p < 1 < q (p < 1/2 makes the ideal torque unbounded on z = 0).
    epsilon : float
        Regulariser of |e|^(p−1) in φ′, rad.
    inertia : array_like, shape (3,) or (3, 3)
        The controller's model of J, kg·m²; default the plant's (see
        :func:`~prescribed.from_plant`).
    """

    # tune ranges (prescribed tune): the stages' gains, a decade each way
    alpha1: float = field(default=2.0, metadata={"tune": (0.2, 20.0, "log")})
    beta1: float = field(default=1.0, metadata={"tune": (0.1, 10.0, "log")})
    alpha2: float = field(default=8.0, metadata={"tune": (0.8, 80.0, "log")})
    beta2: float = field(default=4.0, metadata={"tune": (0.4, 40.0, "log")})
    p: float = 0.7
    q: float = 1.5
    epsilon: float = 1e-3
    inertia: ArrayField = from_plant("inertia")

    def __post_init__(self) -> None:
        freeze_fields(self, positive=("alpha1", "beta1", "alpha2", "beta2", "p", "q", "epsilon"))
        if not (self.p < 1.0 < self.q):
            raise ValueError(f"p must satisfy 0 < p < 1 < q, got p={self.p}, q={self.q}")
        if self.p < 0.5:
            raise ValueError(
                f"p must be ≥ 1/2, got p={self.p}: on the surface z = 0 the ideal "
                f"torque grows like |e|^(2p − 1), unbounded for p < 1/2"
            )

    @property
    def settling_bound(self) -> float:
        """Polyakov's estimate T1 + T2, s (conservative).

        T_i = 1/(α_i(1 − p)) + 1/(β_i(q − 1)). Holds from any initial state for
        the disturbance-free double integrator with an exact inertia model and
        ε → 0; not for disturbed runs.
        """
        return polyakov_bound(self.alpha1, self.beta1, self.p, self.q) + polyakov_bound(
            self.alpha2, self.beta2, self.p, self.q
        )

    @property
    def tight_settling_bound(self) -> float:
        """The sum of the two stages' least settling-time bounds (Aldana-López et al. 2019), s.

        Same conditions as :attr:`settling_bound`; never larger than it.
        """
        return least_fixed_time_bound(
            self.alpha1, self.beta1, self.p, self.q
        ) + least_fixed_time_bound(self.alpha2, self.beta2, self.p, self.q)

    @staticmethod
    def torque(
        t: float, x: np.ndarray, ref: np.ndarray, p: Any, memory: np.ndarray, tau: np.ndarray
    ) -> None:
        """Fixed-time torque (N·m) into ``tau``."""
        axis_torque(t, x, ref, p, _axis, tau)


@jit(inline="always")
def _axis(t, e, e_dot, accel_ref, p):
    pw, qw = p.p, p.q
    a = np.abs(e)
    shaping = p.alpha1 * sig(e, pw) + p.beta1 * sig(e, qw)
    slope = p.alpha1 * pw * (a + p.epsilon) ** (pw - 1.0) + p.beta1 * qw * a ** (qw - 1.0)
    z = e_dot + shaping
    return cascade_acceleration(
        accel_ref, e_dot, slope, p.alpha2 * sig(z, pw) + p.beta2 * sig(z, qw)
    )
