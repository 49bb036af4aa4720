"""Exponential backstepping: the seed paper's after-ts law used from t0.

This is eqs. (17) and (21) with their t ≥ ts branches at all times (constant
gains c1, c2): α = S⁻¹Θ̇d − c1 z1 (as printed) or S⁻¹(Θ̇d − c1 z1)
(corrected), τ = ω×Jω + J(α̇ − Sᵀz1 − c2 z2 − z2). It calls the compiled
law of :mod:`prescribed.control.paper_ppt` with ts = −∞.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from .._checks import ArrayField, freeze_fields
from .._from_plant import from_plant
from ..blocks.layout import enum_code
from .law import law
from .paper_ppt import AfterTs, _after_ts, backstepping_torque

_CORRECTED = enum_code(AfterTs.CORRECTED)


@law(euler_singular=True)
@dataclass(frozen=True, eq=False)
class Backstepping:
    """Backstepping with constant gains, the paper's after-ts law (eqs. 17, 21, t ≥ ts).

    Parameters
    ----------
    c1, c2 : float
        Gains in 1/s; defaults are the paper's c1 = c2 = 5.
    after_ts : AfterTs or str
        The virtual law as printed or corrected.
    inertia : array_like
        The controller's model of J, kg·m²; default the plant's (see
        :func:`~prescribed.from_plant`).
    """

    # tune ranges (prescribed tune): the paper's c1 = c2 = 5 1/s, a decade each way
    c1: float = field(default=5.0, metadata={"tune": (0.5, 50.0, "log")})
    c2: float = field(default=5.0, metadata={"tune": (0.5, 50.0, "log")})
    after_ts: AfterTs = AfterTs.AS_PRINTED
    inertia: ArrayField = from_plant("inertia")

    def __post_init__(self) -> None:
        freeze_fields(self, positive=("c1", "c2"))
        object.__setattr__(self, "after_ts", _after_ts(self.after_ts))

    @staticmethod
    def torque(
        t: float, x: np.ndarray, ref: np.ndarray, p: Any, memory: np.ndarray, tau: np.ndarray
    ) -> None:
        """Eq. (21) with its after-ts branches at all times, into ``tau`` (N·m)."""
        backstepping_torque(
            t, x, ref, -np.inf, 1.0, 1.0, p.c1, p.c2, p.after_ts == _CORRECTED, p.inertia, tau
        )
