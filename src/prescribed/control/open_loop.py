"""The zero-torque controller: free response of the plant."""

from __future__ import annotations

from dataclasses import dataclass

from .law import law


@law
@dataclass(frozen=True)
class ZeroTorque:
    """τ ≡ 0: the torque-free (or disturbance-driven) rigid body."""

    @staticmethod
    def torque(t, x, ref, p, memory, tau):
        """Write τ = 0 into ``tau``."""
        tau[0] = 0.0
        tau[1] = 0.0
        tau[2] = 0.0
