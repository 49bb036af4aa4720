"""The attitude plant of eq. (1): a rigid body with Euler-angle kinematics."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .._checks import inertia_matrix, positive_scalar

#: The seed paper's nominal inertia, Section IV (kg·m²).
PAPER_INERTIA = (0.039, 0.039, 0.071)


@dataclass(frozen=True, eq=False)
class Plant:
    """Rigid-body attitude plant, eq. (1).

    Parameters
    ----------
    inertia : array_like, shape (3,) or (3, 3)
        Inertia J in kg·m², diagonal or full symmetric positive definite.
    gimbal_margin : float
        A run stops with status ``gimbal_lock`` when |θ| > π/2 − gimbal_margin (rad).

    Attributes
    ----------
    inertia_inverse : ndarray, shape (3, 3)
        J⁻¹ in 1/(kg·m²), derived.
    gimbal_limit : float
        π/2 − gimbal_margin in rad, derived.

    The loop reads these fields by name from the plant's record
    (:func:`prescribed.control.layout.records`).
    """

    inertia: np.ndarray = PAPER_INERTIA
    gimbal_margin: float = 0.01
    inertia_inverse: np.ndarray = field(init=False, repr=False)
    gimbal_limit: float = field(init=False, repr=False)

    def __post_init__(self):
        object.__setattr__(self, "inertia", inertia_matrix(self.inertia, "inertia"))
        margin = positive_scalar(self.gimbal_margin, "gimbal_margin")
        if margin >= np.pi / 2:
            raise ValueError(f"gimbal_margin must be < π/2, got {margin}")
        object.__setattr__(self, "gimbal_margin", margin)
        inverse = np.linalg.inv(self.inertia)
        inverse.setflags(write=False)
        object.__setattr__(self, "inertia_inverse", inverse)
        object.__setattr__(self, "gimbal_limit", np.pi / 2 - margin)

    def kinetic_energy(self, rate_body):
        """½ ωᵀJω in J for body rates of shape (..., 3)."""
        w = np.asarray(rate_body, dtype=float)
        return 0.5 * np.einsum("...i,ij,...j->...", w, self.inertia, w)
