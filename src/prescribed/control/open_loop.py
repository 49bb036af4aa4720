"""The zero-torque controller: free response of the plant."""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

from .law import law

if TYPE_CHECKING:
    import numpy as np


@law
@dataclass(frozen=True)
class ZeroTorque:
    """τ ≡ 0: the torque-free (or disturbance-driven) rigid body."""

    @staticmethod
    def torque(
        t: float, x: np.ndarray, ref: np.ndarray, p: Any, memory: np.ndarray, tau: np.ndarray
    ) -> None:
        """Write τ = 0 into ``tau``."""
        tau[0] = 0.0
        tau[1] = 0.0
        tau[2] = 0.0
