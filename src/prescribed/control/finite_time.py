"""Homogeneous finite-time control of the Euler-angle error (Bhat & Bernstein).

Per axis (S. P. Bhat and D. S. Bernstein, "Continuous finite-time
stabilization of the translational and rotational double integrators",
IEEE TAC 43(5), 1998; "Geometric homogeneity with applications to
finite-time stability", MCSS 17, 2005)::

    v = Θ̈d − k1 sig(e)^a1 − k2 sig(ė)^a2,   0 < a2 < 1,  a1 = a2 / (2 − a2)
    τ = ω×Jω + J S⁻¹(Θ)(v − Ṡω)

The disturbance-free error dynamics ë = −k1 sig(e)^a1 − k2 sig(ė)^a2 are
homogeneous of negative degree and globally finite-time stable for all
k1, k2 > 0. The settling time depends on the initial state.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from .._checks import ArrayField, freeze_fields
from .._from_plant import from_plant
from .._jit import jit
from .common import axis_torque, sig
from .law import law


@law(euler_singular=True)
@dataclass(frozen=True, eq=False)
class FiniteTime:
    """Bhat-Bernstein homogeneous finite-time law.

    Parameters
    ----------
    k1 : float
        Gain on sig(e)^a1, rad^(1−a1)/s².
    k2 : float
        Gain on sig(ė)^a2, (rad/s)^(1−a2)/s.
    a2 : float
        Rate exponent in (0, 1); a1 = a2 / (2 − a2).
    inertia : array_like, shape (3,) or (3, 3)
        The controller's model of J, kg·m²; default the plant's (see
        :func:`~prescribed.from_plant`).
    """

    # tune ranges (prescribed tune): the defaults a decade each way; a2 is the exponent
    # that makes the law finite-time and is left as designed
    k1: float = field(default=25.0, metadata={"tune": (2.5, 250.0, "log")})
    k2: float = field(default=10.0, metadata={"tune": (1.0, 100.0, "log")})
    a2: float = 0.7
    inertia: ArrayField = from_plant("inertia")

    def __post_init__(self) -> None:
        freeze_fields(self, positive=("k1", "k2", "a2"))
        if not self.a2 < 1.0:
            raise ValueError(f"a2 must be in (0, 1), got {self.a2}")

    @property
    def a1(self) -> float:
        """Position exponent a2 / (2 − a2)."""
        return self.a2 / (2.0 - self.a2)

    @staticmethod
    def torque(
        t: float, x: np.ndarray, ref: np.ndarray, p: Any, memory: np.ndarray, tau: np.ndarray
    ) -> None:
        """Finite-time torque (N·m) into ``tau``."""
        axis_torque(t, x, ref, p, _axis, tau)


@jit(inline="always")
def _axis(t, e, e_dot, accel_ref, p):
    return accel_ref - p.k1 * sig(e, (p.a2 / (2.0 - p.a2))) - p.k2 * sig(e_dot, p.a2)
