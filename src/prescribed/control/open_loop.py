"""The zero-torque controller: free response of the plant."""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

import numpy as np

from .._jit import jit

ZERO_TORQUE_ID = 0


@dataclass(frozen=True)
class ZeroTorque:
    """τ ≡ 0: the torque-free (or disturbance-driven) rigid body."""

    law_id: ClassVar[int] = ZERO_TORQUE_ID
    memory_size: ClassVar[int] = 0
    deadline: ClassVar[float | None] = None

    def packed(self) -> np.ndarray:
        """No parameters; an array of length 1 keeps the compiled signature uniform."""
        return np.zeros(1)


@jit(inline="always")
def torque(t, x, ref, p, memory, tau):
    """Write τ = 0 into ``tau``."""
    tau[0] = 0.0
    tau[1] = 0.0
    tau[2] = 0.0
