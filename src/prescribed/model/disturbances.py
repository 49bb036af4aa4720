"""Disturbance models and how they enter the plant.

Eq. (1) prints d_τ as a torque (N·m) added to τ. The Section IV study uses
amplitudes of 0.5 on an inertia of 0.039 kg·m², which as a torque is an angular
acceleration of about 12.8 rad/s². The other reading adds d directly to ω̇
(rad/s²). Both are available; :class:`DisturbanceInput` picks one.
"""

from __future__ import annotations

import enum
from dataclasses import dataclass, field

import numpy as np

from .signals import ZERO_SIGNAL, Constant, Sinusoid

# Layout of the packed disturbance parameters used on the compiled path.
D_SIGNAL = slice(0, 12)
D_INPUT_MATRIX = slice(12, 21)
DISTURBANCE_SIZE = 21


class DisturbanceInput(enum.Enum):
    """Where d(t) enters eq. (1)."""

    TORQUE = "torque"  #: J ω̇ = … + τ + d, d in N·m (eq. 1 as printed)
    ACCELERATION = "acceleration"  #: ω̇ = … + d, d in rad/s²


@dataclass(frozen=True, eq=False)
class Disturbance:
    """An additive disturbance d(t) and its input.

    Parameters
    ----------
    signal : Sinusoid or Constant
        d(t), per axis (N·m for ``TORQUE``, rad/s² for ``ACCELERATION``).
    enters : DisturbanceInput or str
        ``"torque"`` or ``"acceleration"``.
    """

    signal: Sinusoid | Constant = field(default=ZERO_SIGNAL)
    enters: DisturbanceInput = DisturbanceInput.TORQUE

    def __post_init__(self):
        if not isinstance(self.signal, Sinusoid | Constant):
            raise TypeError(f"signal must be a Sinusoid or Constant, got {self.signal!r}")
        try:
            object.__setattr__(self, "enters", DisturbanceInput(self.enters))
        except ValueError:
            raise ValueError(f'enters must be "torque" or "acceleration", got '
                             f"{self.enters!r}") from None  # fmt: skip

    def input_matrix(self, inertia) -> np.ndarray:
        """Matrix B with ω̇ = … + B d: J⁻¹ for a torque, I for an acceleration, shape (3, 3)."""
        if self.enters is DisturbanceInput.TORQUE:
            return np.linalg.inv(np.asarray(inertia, dtype=float))
        return np.eye(3)

    def packed(self, inertia) -> np.ndarray:
        """Flat parameter vector for the compiled simulator, shape (DISTURBANCE_SIZE,)."""
        out = np.empty(DISTURBANCE_SIZE)
        out[D_SIGNAL] = self.signal.packed()
        out[D_INPUT_MATRIX] = self.input_matrix(inertia).ravel()
        return out


NO_DISTURBANCE = Disturbance()
