"""The attitude plant of eq. (1): a rigid body, with Euler-angle or quaternion kinematics."""

from __future__ import annotations

import enum
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import ArrayLike

from .._checks import ArrayField, enum_member, inertia_matrix, positive_scalar
from .._from_plant import define_default


class PlantModel(enum.Enum):
    """How the plant carries the attitude.

    ``EULER`` integrates Θ̇ = S(Θ) ω, eq. (2), as the seed paper does; it is
    singular at |θ| = π/2, where a run stops with status ``gimbal_lock``.
    ``QUATERNION`` integrates q̇ = ½ q ⊗ (0, ω) (:mod:`.quaternion`), which has
    no singularity; the law still sees ZYX Euler angles, extracted from q.
    Both share the dynamics J ω̇ = −ω × Jω + τ (+ d).
    """

    EULER = "euler"
    QUATERNION = "quaternion"


PAPER_INERTIA = (0.039, 0.039, 0.071)
"""The seed paper's nominal inertia diag(J), Section IV (kg·m²); :class:`Plant`'s default."""


@dataclass(frozen=True, eq=False)
class Plant:
    """Rigid-body attitude plant, eq. (1).

    Parameters
    ----------
    inertia : array_like, shape (3,) or (3, 3)
        Inertia J in kg·m², diagonal or full symmetric positive definite.
    gimbal_margin : float
        On the Euler model a run stops with status ``gimbal_lock`` when
        |θ| > π/2 − gimbal_margin (rad). On the quaternion model the plant never
        stops there; a law that declares itself singular at |θ| = π/2 (see
        :func:`prescribed.law`) stops with ``law_singular`` when the measured
        |θ| passes the same limit.
    model : PlantModel or str
        ``"euler"`` (the paper's, default) or ``"quaternion"``.

    Attributes
    ----------
    inertia_inverse : ndarray, shape (3, 3)
        J⁻¹ in 1/(kg·m²), derived.
    gimbal_limit : float
        π/2 − gimbal_margin in rad, derived.

    The loop reads these fields by name from the plant's record
    (:func:`prescribed.blocks.layout.records`).
    """

    inertia: ArrayField = PAPER_INERTIA
    gimbal_margin: float = 0.01
    model: PlantModel = PlantModel.EULER
    inertia_inverse: np.ndarray = field(init=False, repr=False)
    gimbal_limit: float = field(init=False, repr=False)

    def __post_init__(self) -> None:
        object.__setattr__(self, "inertia", inertia_matrix(self.inertia, "inertia"))
        margin = positive_scalar(self.gimbal_margin, "gimbal_margin")
        if margin >= np.pi / 2:
            raise ValueError(f"gimbal_margin must be < π/2, got {margin}")
        object.__setattr__(self, "gimbal_margin", margin)
        object.__setattr__(self, "model", enum_member(PlantModel, self.model, "model"))
        inverse = np.linalg.inv(self.inertia)
        inverse.setflags(write=False)
        object.__setattr__(self, "inertia_inverse", inverse)
        object.__setattr__(self, "gimbal_limit", np.pi / 2 - margin)

    def kinetic_energy(self, rate_body: ArrayLike) -> np.ndarray:
        """½ ωᵀJω in J for body rates of shape (..., 3)."""
        w = np.asarray(rate_body, dtype=float)
        return 0.5 * np.einsum("...i,ij,...j->...", w, self.inertia, w)

    @property
    def state_size(self) -> int:
        """Length of the integrated state: 6 (Θ, ω) or 7 (q, ω)."""
        return 7 if self.model is PlantModel.QUATERNION else 6


define_default("inertia", lambda: Plant().inertia)  # what from_plant("inertia") reads unbound
