"""Actuators between the law and the plant: ideal torque, or rotors with limits and lag.

``IdealActuator``: the commanded torque reaches the plant exactly, as in the
seed paper.

``RotorActuator``: at each control instant the commanded torque τ_c and the
hover thrust m·g go through the inverse of eq. (3). With ``yaw_priority="low"``
(the default) the axes are added in PX4's order of priority (its control
allocator with ``MC_AIRMODE`` = 0): the thrust is held, then the roll, pitch
and yaw torques are added one after another, each scaled down as far as
needed to keep every motor within [W_min², W_max²], so that yaw is given up
first and the thrust never. With ``yaw_priority="normal"`` the squared speeds
of the full command are clipped motor by motor, which changes the thrust and
mixes the axes. Unlike PX4 the thrust is held at m·g, never lowered, since the
plant has no translational motion. Each motor
then follows W_c with a first-order lag of time constant T_m,
W(t) = W_c + (W(t_k) − W_c) e^{−(t − t_k)/T_m}, solved exactly between
control instants. The plant receives the torque of eq. (3) at the actual
speeds, evaluated at every integration stage.
"""

from __future__ import annotations

import enum
from dataclasses import dataclass, field
from typing import ClassVar

import numpy as np

from .._checks import enum_member, positive_scalar
from .._jit import jit
from .allocation import fit_wrench
from .rotors import RotorParams


@dataclass(frozen=True, eq=False)
class ActuatorRecord:
    """What the loop reads of an actuator, by name (one record per run).

    Attributes
    ----------
    rotors : bool
        Rotors in the loop (False: the ideal actuator, the other fields unused).
    yaw_low : bool
        Give up yaw torque first.
    time_constant : float
        Motor time constant T_m, s.
    hover_thrust : float
        Total thrust m·g held during allocation, N.
    mixer, mixer_inverse : ndarray, shape (4, 4)
        M of eq. (3) and M⁻¹ (thrust and torques from squared speeds).
    speed2_min, speed2_max : float
        Limits of the squared motor speeds, rad²/s².
    """

    rotors: bool = False
    yaw_low: bool = False
    time_constant: float = 0.0
    hover_thrust: float = 0.0
    mixer: np.ndarray = field(default_factory=lambda: np.zeros((4, 4)))
    mixer_inverse: np.ndarray = field(default_factory=lambda: np.zeros((4, 4)))
    speed2_min: float = 0.0
    speed2_max: float = 0.0


class YawPriority(enum.Enum):
    """How the rotors share out a command they cannot meet."""

    NORMAL = "normal"  #: clip every motor alike
    LOW = "low"  #: thrust held, then roll, pitch, yaw, each reduced as far as needed (PX4)


@dataclass(frozen=True)
class IdealActuator:
    """τ applied = τ commanded (the paper's assumption)."""

    has_rotors: ClassVar[bool] = False

    def as_record(self) -> ActuatorRecord:
        """What the loop reads: ``rotors`` False."""
        return ActuatorRecord()


@dataclass(frozen=True)
class RotorActuator:
    """Rotors of eq. (3) in the loop: allocation, speed limits, first-order motor lag.

    Parameters
    ----------
    rotors : RotorParams
    time_constant : float
        Motor time constant T_m in s (0: speeds follow the command at once).
    yaw_priority : YawPriority or str
        ``"low"`` (default: PX4's order, thrust, roll, pitch, then yaw; see the
        module docstring) or ``"normal"`` (clip each motor).
    """

    rotors: RotorParams = field(default_factory=RotorParams)
    time_constant: float = 0.02
    yaw_priority: YawPriority = YawPriority.LOW

    has_rotors: ClassVar[bool] = True

    def __post_init__(self) -> None:
        positive_scalar(self.time_constant, "time_constant", allow_zero=True)
        object.__setattr__(
            self, "yaw_priority", enum_member(YawPriority, self.yaw_priority, "yaw_priority")
        )

    def as_record(self) -> ActuatorRecord:
        """What the loop reads: the mixer of eq. (3), its inverse, limits and lag."""
        m = self.rotors.mixer_matrix()
        return ActuatorRecord(
            rotors=True,
            yaw_low=self.yaw_priority is YawPriority.LOW,
            time_constant=self.time_constant,
            hover_thrust=self.rotors.hover_thrust,
            mixer=m,
            mixer_inverse=np.linalg.inv(m),
            speed2_min=self.rotors.speed_min**2,
            speed2_max=self.rotors.speed_max**2,
        )

    def authority(self, thrust: float | None = None) -> np.ndarray:
        """The largest torque each axis can have alone, the others zero, at thrust F.

        Parameters
        ----------
        thrust : float, optional
            The thrust held, N (default the hover thrust m·g).

        Returns
        -------
        ndarray, shape (3,)
            τ_max per axis (roll, pitch, yaw) in N·m, the same for ±τ: the motors
            stay within their speed limits for |τ_i| ≤ τ_max,i.
        """
        f = self.rotors.hover_thrust if thrust is None else float(thrust)
        inverse = np.linalg.inv(self.rotors.mixer_matrix())
        base = inverse[:, 0] * f
        lo, hi = self.rotors.speed_min**2, self.rotors.speed_max**2
        if np.any(base < lo) or np.any(base > hi):
            return np.zeros(3)
        out = np.empty(3)
        for axis in range(3):
            column = inverse[:, axis + 1]
            room = [
                (hi - b) / c if c > 0 else (b - lo) / -c
                for b, c in zip(base, column, strict=True)
                if c != 0
            ]
            down = [
                (b - lo) / c if c > 0 else (hi - b) / -c
                for b, c in zip(base, column, strict=True)
                if c != 0
            ]
            out[axis] = min(min(room), min(down))
        return out

    def hover_speed(self) -> float:
        """Motor speed at hover with zero torque, rad/s (the initial speed of a run)."""
        return float(np.sqrt(self.rotors.hover_thrust / (4 * self.rotors.lift_coefficient)))


Actuator = IdealActuator | RotorActuator
IDEAL_ACTUATOR = IdealActuator()


@jit
def allocate(act_p, tau, speed_cmd):
    """Inverse allocation with limits; writes commanded speeds W_c (rad/s, shape (4,)).

    The squared speeds M⁻¹ (m g, τ) are kept within [W_min², W_max²] by
    :func:`prescribed.model.allocation.fit_wrench` (with ``yaw_priority = "low"``, thrust,
    then roll, pitch, yaw). Returns True when the command had to be changed to respect
    the limits (yaw reduced or speeds clipped).
    """
    saturated = fit_wrench(
        act_p.mixer_inverse,
        act_p.hover_thrust,
        tau,
        act_p.speed2_min,
        act_p.speed2_max,
        act_p.yaw_low,
        speed_cmd,
    )
    for i in range(4):
        speed_cmd[i] = np.sqrt(speed_cmd[i])
    return saturated


@jit(inline="always")
def speeds_at(act_p, speed_cmd, speed0, elapsed, out):
    """Motor speeds ``elapsed`` s after a command, from speeds ``speed0`` (first-order lag)."""
    tc = act_p.time_constant
    decay = np.exp(-elapsed / tc) if tc > 0.0 else 0.0
    for i in range(4):
        out[i] = speed_cmd[i] + (speed0[i] - speed_cmd[i]) * decay


@jit(inline="always")
def rotor_torque(act_p, speed):
    """Body torque of eq. (3) at motor speeds ``speed`` (rad/s), a 3-tuple in N·m."""
    m = act_p.mixer
    w0, w1, w2, w3 = speed[0] ** 2, speed[1] ** 2, speed[2] ** 2, speed[3] ** 2
    return (
        m[1, 0] * w0 + m[1, 1] * w1 + m[1, 2] * w2 + m[1, 3] * w3,
        m[2, 0] * w0 + m[2, 1] * w1 + m[2, 2] * w2 + m[2, 3] * w3,
        m[3, 0] * w0 + m[3, 1] * w1 + m[3, 2] * w2 + m[3, 3] * w3,
    )
