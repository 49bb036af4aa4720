"""Predefined-time cascade (Sánchez-Torres et al. 2018 family).

First-order building block (J. D. Sánchez-Torres, D. Gómez-Gutiérrez,
E. López, A. G. Loukianov, "A class of predefined-time stable dynamical
systems", IMA J. Mathematical Control and Information 35, 2018):
ẋ = −(1/(T_c p)) exp(|x|^p) sig(x)^(1−p), 0 < p ≤ 1. From x(0) it settles at
t = T_c (1 − exp(−|x(0)|^p)) < T_c, so T_c is the least bound uniform in x(0),
set directly by the designer.

Per axis the law cascades two such blocks (``common.cascade_acceleration``)
with predefined times T1 (attitude stage) and T2 (rate stage)::

    φ(e) = exp(|e|^p) sig(e)^(1−p) / (T1 p)
    z    = ė + φ(e),   ż = −exp(|z|^p) sig(z)^(1−p) / (T2 p)
    v    = Θ̈d − φ′(e) ė − exp(|z|^p) sig(z)^(1−p) / (T2 p)

    φ′(e) = exp(|e|^p) (p + (1 − p) |e|^(−p)) / (T1 p)     (e ≠ 0)

Admitted exponents: 0 < p ≤ 1/2. On z = 0 the error slides with ė = −φ(e), so
ë = φ(e) φ′(e) ≈ (1 − p) |e|^(1−2p) / (T1 p)² as e → 0: bounded for p ≤ 1/2
(at p = 1/2 bounded but discontinuous, a jump of 4/T1² across e = 0),
unbounded for p > 1/2, where the sampled torque's chattering grows as the
control period shrinks. At p = 1, which the block itself allows, φ jumps by
2/T1 at e = 0 and φ′ has a Dirac part the formula above cannot carry: the
cascade then misses its bound (from random states every run settled after
T1 + T2). Off the surface (e crossing 0 with z ≠ 0) φ′ ė is unbounded for
every p < 1; the law evaluates |e|^(−p) as (|e| + ε)^(−p).

Settling-time bound (:attr:`PredefinedTime.settling_bound`). With an exact
inertia model, no disturbance and ε → 0 the error dynamics per axis are this
cascade: z settles within T2, then e within T1, from any initial state, so
the settling time is below T1 + T2. Each T_i is the least bound of its stage;
their sum bounds the cascade but is not attained by it. It says nothing about
runs with a disturbance or a wrong inertia.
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


@law(euler_singular=True)
@dataclass(frozen=True, eq=False)
class PredefinedTime:
    """Predefined-time cascade law.

    Parameters
    ----------
    t1, t2 : float
        Predefined times of the attitude and rate stages, s.
    p : float
        Exponent in (0, 1/2] (p > 1/2 makes the ideal torque unbounded on z = 0).
    epsilon : float
        Regulariser in φ′, rad.
    inertia : array_like, shape (3,) or (3, 3)
        The controller's model of J, kg·m²; default the plant's (see
        :func:`~prescribed.from_plant`).
    """

    # tune ranges (prescribed tune): the stage times within the suite's 6 s deadline
    t1: float = field(default=3.0, metadata={"tune": (0.5, 4.0, "log")})
    t2: float = field(default=1.0, metadata={"tune": (0.2, 2.0, "log")})
    p: float = 0.5
    epsilon: float = 1e-3
    inertia: ArrayField = from_plant("inertia")

    def __post_init__(self) -> None:
        freeze_fields(self, positive=("t1", "t2", "p", "epsilon"))
        if self.p > 0.5:
            jump = ", and at p = 1 φ jumps at e = 0" if self.p == 1.0 else ""
            raise ValueError(
                f"p must be in (0, 1/2], got p={self.p}: on the surface z = 0 "
                f"the ideal torque grows like |e|^(1 − 2p), unbounded for "
                f"p > 1/2{jump}"
            )

    @property
    def settling_bound(self) -> float:
        """T1 + T2, s: the designer's bound on the settling time.

        Holds from any initial state for the disturbance-free double integrator
        with an exact inertia model and ε → 0; not for disturbed runs.
        """
        return self.t1 + self.t2

    @staticmethod
    def torque(
        t: float, x: np.ndarray, ref: np.ndarray, p: Any, memory: np.ndarray, tau: np.ndarray
    ) -> None:
        """Predefined-time torque (N·m) into ``tau``."""
        axis_torque(t, x, ref, p, _axis, tau)


@jit(inline="always")
def _block(x, t_c, pw):
    return np.exp(np.abs(x) ** pw) * sig(x, 1.0 - pw) / (t_c * pw)


@jit(inline="always")
def _axis(t, e, e_dot, accel_ref, p):
    pw = p.p
    a = np.abs(e)
    shaping = _block(e, p.t1, pw)
    slope = np.exp(a**pw) * (pw + (1.0 - pw) * (a + p.epsilon) ** (-pw)) / (p.t1 * pw)
    z = e_dot + shaping
    return cascade_acceleration(accel_ref, e_dot, slope, _block(z, p.t2, pw))
