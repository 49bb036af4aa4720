"""A user's own attitude law, written on the public law protocol.

Run it with ``python examples/custom_law.py``, or name it in a scenario file:
``[controller] kind = "my_laws:PD"`` (see ``examples/pd.toml``).
"""

from dataclasses import dataclass

import prescribed as ps


@ps.law
@dataclass(frozen=True)
class PD:
    """PD on Euler-angle errors (N·m)."""

    kp: float = 2.0
    kd: float = 0.3

    @staticmethod
    def torque(t, x, ref, p, memory, tau):  # compiled by the package with Numba
        for i in range(3):
            tau[i] = -p.kp * (x[i] - ref[i]) - p.kd * x[3 + i]


@ps.law(memory_size=3)
@dataclass(frozen=True)
class PID:
    """PD plus an integral of the Euler-angle error kept in the law's memory (N·m)."""

    kp: float = 2.0
    ki: float = 0.5
    kd: float = 0.3
    dt: float = 1e-3  # the control period the integral assumes, s

    @staticmethod
    def torque(t, x, ref, p, memory, tau):
        for i in range(3):
            e = x[i] - ref[i]
            memory[i] += e * p.dt
            tau[i] = -p.kp * e - p.ki * memory[i] - p.kd * x[3 + i]
