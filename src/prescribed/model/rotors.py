"""The + configuration rotor mixer of eq. (3), inverse allocation and motor limits.

Eq. (3) maps squared rotor speeds W² (rad²/s²) to total thrust F (N) and body
torques τ (N·m)::

    [F, τ1, τ2, τ3]ᵀ = M [W1², W2², W3², W4²]ᵀ
    M = [[ c_v,    c_v,    c_v,    c_v  ],
         [ 0,     −c_v l,  0,      c_v l],
         [ c_v l,  0,     −c_v l,  0    ],
         [ c_τ,   −c_τ,    c_τ,   −c_τ  ]]

The paper gives no rotor data. The defaults describe a representative 2 kg,
0.5 m-diagonal quadrotor whose inertia matches the paper's
J = diag(0.039, 0.039, 0.071) kg·m²: l = 0.25 m, c_v = 2.98e-5 N·s²/rad²,
c_τ = 1.14e-6 N·m·s²/rad², 0 ≤ W ≤ 750 rad/s (hover near W = 405 rad/s).
With the hover thrust m·g held, the torque one axis can have alone
(:meth:`prescribed.model.actuators.RotorActuator.authority`) is
2 c_v l W_h² ≈ 2.45 N·m in roll and pitch and 4 c_τ W_h² ≈ 0.75 N·m in yaw,
W_h² = m g / (4 c_v): the lower speed limit binds first. Only without the
thrust constraint could one rotor pair reach c_v l W_max² ≈ 4.2 N·m.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

from .._checks import positive_scalar
from .._from_plant import define_default

GRAVITY = 9.81  # m/s²


@dataclass(frozen=True)
class RotorParams:
    """Rotor geometry, coefficients and speed limits for eq. (3).

    Parameters
    ----------
    arm_length : float
        l, centre to rotor axis, m.
    lift_coefficient : float
        c_v > 0, thrust per squared speed, N·s²/rad².
    drag_coefficient : float
        c_τ > 0, reaction torque per squared speed, N·m·s²/rad².
    speed_min, speed_max : float
        Motor-speed limits W_min ≤ W ≤ W_max in rad/s.
    mass : float
        Vehicle mass in kg, for the hover thrust m·g.
    """

    arm_length: float = 0.25
    lift_coefficient: float = 2.98e-5
    drag_coefficient: float = 1.14e-6
    speed_min: float = 0.0
    speed_max: float = 750.0
    mass: float = 2.0

    def __post_init__(self) -> None:
        for name in ("arm_length", "lift_coefficient", "drag_coefficient", "speed_max", "mass"):
            positive_scalar(getattr(self, name), name)
        positive_scalar(self.speed_min, "speed_min", allow_zero=True)
        if self.speed_min >= self.speed_max:
            raise ValueError(
                f"speed_min must be < speed_max, got {self.speed_min} ≥ {self.speed_max}"
            )

    @property
    def hover_thrust(self) -> float:
        """m·g in N."""
        return self.mass * GRAVITY

    def mixer_matrix(self) -> np.ndarray:
        """M of eq. (3), shape (4, 4)."""
        cv, ct, arm = self.lift_coefficient, self.drag_coefficient, self.arm_length
        return np.array(
            [
                [cv, cv, cv, cv],
                [0.0, -cv * arm, 0.0, cv * arm],
                [cv * arm, 0.0, -cv * arm, 0.0],
                [ct, -ct, ct, -ct],
            ]
        )

    def forward(self, speed_squared: ArrayLike) -> tuple[np.ndarray, np.ndarray]:
        """Thrust and torque from squared speeds, eq. (3).

        Parameters
        ----------
        speed_squared : array_like, shape (..., 4)
            W_i² in rad²/s².

        Returns
        -------
        thrust : ndarray, shape (...,)
            F in N.
        torque : ndarray, shape (..., 3)
            τ in N·m.
        """
        w2 = np.asarray(speed_squared, dtype=float)
        out = w2 @ self.mixer_matrix().T
        return out[..., 0], out[..., 1:]

    def allocate(self, thrust: ArrayLike, torque: ArrayLike) -> np.ndarray:
        """Inverse allocation: the squared speeds W² (shape (..., 4)) that give (F, τ) exactly.

        The result may lie outside the motor limits; see :meth:`saturate`.
        """
        wrench = np.concatenate(
            [np.asarray(thrust, dtype=float)[..., None], np.asarray(torque, dtype=float)], axis=-1
        )
        return wrench @ np.linalg.inv(self.mixer_matrix()).T

    def saturate(self, speed_squared: ArrayLike) -> np.ndarray:
        """Clip squared speeds to [W_min², W_max²]; shape preserved."""
        return np.clip(speed_squared, self.speed_min**2, self.speed_max**2)

    def achieved(
        self, thrust: ArrayLike, torque: ArrayLike
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """Allocate, saturate, and report what the rotors actually produce.

        Returns
        -------
        speed : ndarray, shape (..., 4)
            Motor speeds W in rad/s after the limits.
        thrust : ndarray, shape (...,)
            Achieved F in N.
        torque : ndarray, shape (..., 3)
            Achieved τ in N·m.
        saturated : ndarray of bool, shape (...,)
            True where any motor hit a limit.
        """
        w2 = self.allocate(thrust, torque)
        clipped = self.saturate(w2)
        f, tau = self.forward(clipped)
        saturated = np.any(clipped != w2, axis=-1)
        return np.sqrt(clipped), f, tau, saturated


def _default_rotor(name: str) -> float:
    """The default rotors' ``name``: what ``from_plant(name)`` reads unbound or without rotors."""
    return float(getattr(RotorParams(), name))


for _name in (
    "arm_length",
    "lift_coefficient",
    "drag_coefficient",
    "speed_min",
    "speed_max",
    "mass",
):
    define_default(_name, functools.partial(_default_rotor, _name))
