"""Sliding-mode control with a boundary layer, on the Euler-angle error.

Per axis, with e = Θ − Θd and ė = S(Θ)ω − Θ̇d (Slotine & Li, *Applied
Nonlinear Control*, 1991, ch. 7; Utkin 1977)::

    s = ė + λ e
    v = Θ̈d − λ ė − k · φ(s / w),     k = δ + η
    τ = ω×Jω + J S⁻¹(Θ)(v − Ṡω)       (see controllers.common)

φ is the saturation ``sat`` or ``tanh`` over a boundary layer of width w.
With the model exact, the disturbance enters the error dynamics as
S(Θ) J⁻¹ d (torque reading) or S(Θ) d (acceleration reading). If its size
per axis is at most δ (rad/s²), k = δ + η makes the layer |s| ≤ w attractive
with reaching rate η. The defaults take δ = 0.6 rad/s², about ‖S‖ times the
paper's 0.5 in the acceleration reading.
"""

from __future__ import annotations

import enum
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from .._checks import ArrayField, enum_member, freeze_fields
from .._from_plant import from_plant
from .._jit import jit
from ..blocks.layout import enum_code
from .common import axis_torque
from .law import law


class Boundary(enum.Enum):
    """The boundary-layer function φ of the sliding-mode law."""

    SAT = "sat"  #: saturation, φ(r) = clip(r, −1, 1)
    TANH = "tanh"  #: φ(r) = tanh(r)


_TANH = enum_code(Boundary.TANH)


@law(euler_singular=True)
@dataclass(frozen=True, eq=False)
class SlidingMode:
    """Boundary-layer sliding-mode control.

    Parameters
    ----------
    lam : float
        Surface slope λ, 1/s.
    delta : float
        Bound δ on the disturbance in the Euler error dynamics, rad/s².
    eta : float
        Reaching margin η, rad/s².
    width : float
        Boundary-layer width w, rad/s.
    boundary : Boundary or str
        ``"sat"`` or ``"tanh"``.
    inertia : array_like, shape (3,) or (3, 3)
        The controller's model of J, kg·m²; default the plant's (see
        :func:`~prescribed.from_plant`).
    """

    # tune ranges (prescribed tune): the surface slope λ = 5 1/s and the reaching rate
    # η = 0.5 rad/s², a decade each way; δ (a bound on the disturbance) and the boundary
    # layer are set by the vehicle and the sensors, not tuned
    lam: float = field(default=5.0, metadata={"tune": (0.5, 50.0, "log")})
    delta: float = 0.6
    eta: float = field(default=0.5, metadata={"tune": (0.05, 5.0, "log")})
    width: float = 0.05
    boundary: Boundary = Boundary.SAT
    inertia: ArrayField = from_plant("inertia")

    def __post_init__(self) -> None:
        freeze_fields(self, positive=("lam", "eta", "width"), non_negative=("delta",))
        object.__setattr__(self, "boundary", enum_member(Boundary, self.boundary, "boundary"))

    @property
    def switching_gain(self) -> float:
        """k = δ + η in rad/s²."""
        return self.delta + self.eta

    @staticmethod
    def torque(
        t: float, x: np.ndarray, ref: np.ndarray, p: Any, memory: np.ndarray, tau: np.ndarray
    ) -> None:
        """Sliding-mode torque (N·m) into ``tau``."""
        axis_torque(t, x, ref, p, _axis, tau)


@jit(inline="always")
def _axis(t, e, e_dot, accel_ref, p):
    s = e_dot + p.lam * e
    r = s / p.width
    switch = np.tanh(r) if p.boundary == _TANH else min(max(r, -1.0), 1.0)
    return accel_ref - p.lam * e_dot - (p.delta + p.eta) * switch
