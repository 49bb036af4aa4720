"""Exponential backstepping: the seed paper's after-ts law used from t0.

This is eqs. (17) and (21) with their t ≥ ts branches at all times (constant
gains c1, c2): α = S⁻¹Θ̇d − c1 z1 (as printed) or S⁻¹(Θ̇d − c1 z1)
(corrected), τ = ω×Jω + J(α̇ − Sᵀz1 − c2 z2 − z2). It shares the compiled
law of :mod:`prescribed.control.paper_ppt` with ts = −∞.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

import numpy as np

from .._checks import freeze_fields
from ..model.plant import PAPER_INERTIA
from .paper_ppt import PAPER_PPT_ID, AfterTs, PaperPPT


@dataclass(frozen=True, eq=False)
class Backstepping:
    """Backstepping with constant gains, the paper's after-ts law (eqs. 17, 21, t ≥ ts).

    Parameters
    ----------
    c1, c2 : float
        Gains in 1/s; defaults are the paper's c1 = c2 = 5.
    after_ts : AfterTs
        The virtual law as printed or corrected.
    inertia : array_like
        The controller's model of J, kg·m².
    """

    c1: float = 5.0
    c2: float = 5.0
    after_ts: AfterTs = AfterTs.AS_PRINTED
    inertia: np.ndarray = PAPER_INERTIA

    law_id: ClassVar[int] = PAPER_PPT_ID
    memory_size: ClassVar[int] = 0
    deadline: ClassVar[float | None] = None

    def __post_init__(self):
        freeze_fields(self, positive=("c1", "c2"))

    def packed(self) -> np.ndarray:
        """The paper law's parameters with ts = −∞, so that t ≥ ts always."""
        p = PaperPPT(ts=1.0, c1=self.c1, c2=self.c2, after_ts=self.after_ts,
                     inertia=self.inertia).packed()  # fmt: skip
        p[0] = -np.inf
        return p
