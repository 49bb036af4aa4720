"""The attitude plant of eq. (1): a rigid body with Euler-angle kinematics."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .._checks import inertia_matrix, positive_scalar

#: The seed paper's nominal inertia, Section IV (kg·m²).
PAPER_INERTIA = (0.039, 0.039, 0.071)

# Layout of the packed plant parameters used on the compiled path.
P_INERTIA = slice(0, 9)
P_INERTIA_INV = slice(9, 18)
P_GIMBAL_LIMIT = 18
PLANT_SIZE = 19


@dataclass(frozen=True, eq=False)
class Plant:
    """Rigid-body attitude plant, eq. (1).

    Parameters
    ----------
    inertia : array_like, shape (3,) or (3, 3)
        Inertia J in kg·m², diagonal or full symmetric positive definite.
    gimbal_margin : float
        A run stops with status ``gimbal_lock`` when |θ| > π/2 − gimbal_margin (rad).
    """

    inertia: np.ndarray = PAPER_INERTIA
    gimbal_margin: float = 0.01

    def __post_init__(self):
        object.__setattr__(self, "inertia", inertia_matrix(self.inertia, "inertia"))
        margin = positive_scalar(self.gimbal_margin, "gimbal_margin")
        if margin >= np.pi / 2:
            raise ValueError(f"gimbal_margin must be < π/2, got {margin}")
        object.__setattr__(self, "gimbal_margin", margin)

    def packed(self) -> np.ndarray:
        """Flat parameter vector for the compiled simulator, shape (PLANT_SIZE,)."""
        out = np.empty(PLANT_SIZE)
        out[P_INERTIA] = self.inertia.ravel()
        out[P_INERTIA_INV] = np.linalg.inv(self.inertia).ravel()
        out[P_GIMBAL_LIMIT] = np.pi / 2 - self.gimbal_margin
        return out

    def kinetic_energy(self, rate_body):
        """½ ωᵀJω in J for body rates of shape (..., 3)."""
        w = np.asarray(rate_body, dtype=float)
        return 0.5 * np.einsum("...i,ij,...j->...", w, self.inertia, w)
