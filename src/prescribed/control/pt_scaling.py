"""Prescribed-time control by time-varying scaling (Song, Wang, Holloway, Krstic 2017).

Y. Song, Y. Wang, J. Holloway, M. Krstic, "Time-varying feedback for
regulation of normal-form nonlinear systems in prescribed finite time",
Automatica 83, 2017, scale the error by μ(t) = (ts / (ts − t))^h, which grows
without bound as t → ts; μ̇/μ = h / (ts − t). Per axis, with e = Θ − Θd::

    α  = −(k1 + h/(ts − t)) e                 (asks ė = α)
    z  = ė − α
    v  = Θ̈d + α̇ − (k2 + h/(ts − t)) z − e
    α̇ = −h e/(ts − t)² − (k1 + h/(ts − t)) ė

With w1 = μ e and w2 = μ z this gives ẇ1 = −k1 w1 + w2 and
ẇ2 = −k2 w2 − w1, so V = (w1² + w2²)/2 decays and e = w1/μ → 0 as t → ts.

After ts (explicit choice): the h/(ts − t) terms are dropped, leaving
backstepping with constant gains k1, k2. This is the same switch the seed
paper makes, and it keeps the gains finite for t ≥ ts.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .._checks import freeze_fields
from .._jit import jit
from ..model.plant import PAPER_INERTIA
from .common import axis_torque
from .law import law


@law
@dataclass(frozen=True, eq=False)
class PTScaling:
    """Prescribed-time law with time-varying scaling μ(t) = (ts/(ts − t))^h.

    Parameters
    ----------
    ts : float
        Prescribed time, s.
    h : float
        Scaling exponent (dimensionless), > 0.
    k1, k2 : float
        Constant gains, 1/s (default 5, the paper's c1 = c2).
    inertia : the controller's model of J, kg·m².
    """

    ts: float = 6.0
    h: float = 2.0
    k1: float = 5.0
    k2: float = 5.0
    inertia: np.ndarray = PAPER_INERTIA

    def __post_init__(self):
        freeze_fields(self, positive=("ts", "h", "k1", "k2"))

    @property
    def deadline(self) -> float:
        """ts in s, used by the metrics."""
        return self.ts

    @staticmethod
    def torque(t, x, ref, p, memory, tau):
        """Prescribed-time scaling torque (N·m) into ``tau``."""
        axis_torque(t, x, ref, p, _axis, tau)


@jit(inline="always")
def _axis(t, e, e_dot, accel_ref, p):
    ts = p.ts
    rate = p.h / (ts - t) if t < ts else 0.0  # μ̇/μ before ts, 0 after
    g1 = p.k1 + rate
    alpha = -g1 * e
    alpha_dot = -(rate * rate / p.h) * e - g1 * e_dot if t < ts else -g1 * e_dot
    z = e_dot - alpha
    return accel_ref + alpha_dot - (p.k2 + rate) * z - e
