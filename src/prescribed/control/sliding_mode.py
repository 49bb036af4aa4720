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

from dataclasses import dataclass
from typing import ClassVar

import numpy as np

from .._checks import freeze_fields
from .._jit import jit
from ..model.plant import PAPER_INERTIA
from .common import computed_torque, euler_errors

SMC_ID = 3
K_LAMBDA, K_GAIN, K_WIDTH, K_TANH, K_INERTIA = 0, 1, 2, 3, 4
SMC_SIZE = 13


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
    boundary : str
        ``"sat"`` or ``"tanh"``.
    inertia : the controller's model of J, kg·m².
    """

    lam: float = 5.0
    delta: float = 0.6
    eta: float = 0.5
    width: float = 0.05
    boundary: str = "sat"
    inertia: np.ndarray = PAPER_INERTIA

    law_id: ClassVar[int] = SMC_ID
    memory_size: ClassVar[int] = 0
    deadline: ClassVar[float | None] = None

    def __post_init__(self):
        freeze_fields(self, positive=("lam", "eta", "width"), non_negative=("delta",))
        if self.boundary not in ("sat", "tanh"):
            raise ValueError(f'boundary must be "sat" or "tanh", got {self.boundary!r}')

    @property
    def switching_gain(self) -> float:
        """k = δ + η in rad/s²."""
        return self.delta + self.eta

    def packed(self) -> np.ndarray:
        """Flat parameters, shape (SMC_SIZE,)."""
        head = [self.lam, self.switching_gain, self.width, 1.0 if self.boundary == "tanh" else 0.0]
        return np.concatenate([head, self.inertia.ravel()])


@jit(inline="always")
def _axis(e, e_dot, accel_ref, p):
    s = e_dot + p[K_LAMBDA] * e
    r = s / p[K_WIDTH]
    switch = np.tanh(r) if p[K_TANH] != 0.0 else min(max(r, -1.0), 1.0)
    return accel_ref - p[K_LAMBDA] * e_dot - p[K_GAIN] * switch


@jit(inline="always")
def torque(t, x, ref, p, memory, tau):
    """Sliding-mode torque (N·m) into ``tau``."""
    e, e_dot = euler_errors(x, ref)
    computed_torque(x, p[K_INERTIA : K_INERTIA + 9], _axis(e[0], e_dot[0], ref[6], p),
                    _axis(e[1], e_dot[1], ref[7], p), _axis(e[2], e_dot[2], ref[8], p),
                    tau)  # fmt: skip
