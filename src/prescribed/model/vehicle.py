"""The multirotor as it flies: mass, inertia, rotor layout, rotor and motor coefficients.

Frames and numbering follow RotorPy (``rotorpy.vehicles.multirotor``): the world
frame has z up and gravity along −z; the body frame has x forward, y left, z up;
rotor i sits at r_i (body frame, m) and pushes T_i = k_η η_i² along body z;
its reaction moment about body z is d_i k_m η_i², d_i = ±1 its spin direction.
The body wrench of rotor thrusts f = (T_1, …, T_n) is

    [F, M_x, M_y, M_z]ᵀ = A f,   A = [[1, …, 1], [y_1, …, y_n], [−x_1, …, −x_n],
                                      [d_1 k_m/k_η, …, d_n k_m/k_η]],

(M = Σ r_i × T_i e_3 + Σ d_i k_m η_i² e_3), RotorPy's ``f_to_TM``. Allocation
inverts it with the pseudo-inverse A⁺ (n × 4; A⁻¹ for four rotors), see
:func:`allocate_thrusts`.

Presets (each field can be overridden):

- ``crazyflie``: RotorPy 3.0.0's ``rotorpy/vehicles/crazyflie_params.py``
  ``quad_params`` (Forster 2015, Bitcraze measurements): m = 0.03 kg,
  J = diag(1.43e-5, 1.43e-5, 2.89e-5) kg·m², X frame of arm d = 0.043 m,
  k_η = 2.3e-8 N/(rad/s)², k_m = 7.8e-10 N·m/(rad/s)², τ_m = 0.072 s,
  0 ≤ η ≤ 2500 rad/s, c_D = 0.
- ``hummingbird``: RotorPy 3.0.0's ``hummingbird_params.py`` (AscTec Hummingbird):
  m = 0.5 kg, J = diag(3.65e-3, 3.68e-3, 7.03e-3) kg·m², X frame of d = 0.17 m,
  k_η = 5.57e-6, k_m = 1.36e-7, τ_m = 0.005 s, 0 ≤ η ≤ 1500 rad/s,
  c_D = (0.5e-2, 0.5e-2, 1e-2) N/(m/s)².
- ``paper``: the seed paper's J = diag(0.039, 0.039, 0.071) kg·m² on the
  representative vehicle of :mod:`prescribed.model.rotors` (the paper gives no
  rotor data): m = 2 kg, + frame of arm 0.25 m, k_η = 2.98e-5, k_m = 1.14e-6,
  τ_m = 0.02 s, 0 ≤ η ≤ 750 rad/s. Its rotors are numbered from +x clockwise
  seen from above; eq. (3) numbers the same vehicle with rotors 1 and 3
  swapped (both spin +1, so the vehicle is the same).

RotorPy's rotor drag (k_d, k_z), translational lift (k_h) and flapping (k_flap)
are not modelled: the rotors give thrust along body z and a yaw moment only.
"""

from __future__ import annotations

import enum
from collections import namedtuple
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import ArrayLike

from .._checks import enum_member, inertia_matrix, positive_scalar
from .._jit import jit
from .allocation import fit_wrench
from .rotors import GRAVITY


class Frame(enum.Enum):
    """How rotors are laid out round the body z axis when no positions are given.

    ``X``: rotor k (0-based) at angle π/n − 2πk/n from body x (RotorPy's order for
    n = 4: front-left, front-right, back-right, back-left). ``PLUS``: at −2πk/n,
    rotor 1 on body x. Spin directions alternate +1, −1, … .
    """

    X = "x"
    PLUS = "+"


def frame_positions(frame: Frame | str, arm_length: float, rotors: int) -> np.ndarray:
    """Rotor positions (n, 3) in m, in the body frame, of a symmetric ``frame``."""
    frame = enum_member(Frame, frame, "frame")
    k = np.arange(rotors)
    offset = np.pi / rotors if frame is Frame.X else 0.0
    angle = offset - 2.0 * np.pi * k / rotors
    out = np.zeros((rotors, 3))
    out[:, 0], out[:, 1] = arm_length * np.cos(angle), arm_length * np.sin(angle)
    return out


def alternating_directions(rotors: int) -> np.ndarray:
    """Spin directions +1, −1, … of ``rotors`` rotors (RotorPy's [1, −1, 1, −1])."""
    return np.where(np.arange(rotors) % 2 == 0, 1.0, -1.0)


#: The RotorPy presets and the paper's vehicle (see the module docstring).
PRESETS = {
    "crazyflie": dict(
        mass=0.03,
        inertia=(1.43e-5, 1.43e-5, 2.89e-5),
        frame="x",
        arm_length=0.043,
        thrust_coefficient=2.3e-08,
        moment_coefficient=7.8e-10,
        motor_time_constant=0.072,
        speed_min=0.0,
        speed_max=2500.0,
        drag=(0.0, 0.0, 0.0),
    ),
    "hummingbird": dict(
        mass=0.5,
        inertia=(3.65e-3, 3.68e-3, 7.03e-3),
        frame="x",
        arm_length=0.17,
        thrust_coefficient=5.57e-06,
        moment_coefficient=1.36e-07,
        motor_time_constant=0.005,
        speed_min=0.0,
        speed_max=1500.0,
        drag=(0.5e-2, 0.5e-2, 1e-2),
    ),
    "paper": dict(
        mass=2.0,
        inertia=(0.039, 0.039, 0.071),
        frame="+",
        arm_length=0.25,
        thrust_coefficient=2.98e-5,
        moment_coefficient=1.14e-6,
        motor_time_constant=0.02,
        speed_min=0.0,
        speed_max=750.0,
        drag=(0.0, 0.0, 0.0),
    ),
}

_AXES = ("x", "y", "z")


@dataclass(frozen=True, eq=False)
class Vehicle:
    """A multirotor: rigid body, rotors along body z, first-order motors.

    Parameters
    ----------
    mass : float
        m, kg.
    inertia : array_like, shape (3,) or (3, 3)
        J about the centre of mass in body axes, kg·m².
    frame : Frame or str
        ``"x"`` or ``"+"``: the layout made when ``rotor_positions`` is not given.
    arm_length : float
        Centre to rotor axis, m (for ``frame``).
    rotors : int
        Number of rotors n ≥ 4 (for ``frame``).
    rotor_positions : array_like, shape (n, 3), optional
        r_i in the body frame, m; default the ``frame`` layout.
    rotor_directions : array_like, shape (n,), optional
        d_i = +1 or −1 (the sign of rotor i's moment about body z); default alternating.
    thrust_coefficient : float
        k_η, N/(rad/s)².
    moment_coefficient : float
        k_m, N·m/(rad/s)².
    motor_time_constant : float
        τ_m in s (0: the speeds follow the command at once).
    speed_min, speed_max : float
        η limits, rad/s.
    drag : array_like, shape (3,)
        Parasitic drag c_D in body axes, N/(m/s)²: D_B = −‖v_B‖ diag(c_D) v_B with
        v_B the body-frame airspeed (used where the plant enables drag).

    Raises
    ------
    ValueError
        ``"<field> <rule>"``: a bad value, a vehicle whose rotors at full speed lift
        less than its weight, or a layout that makes no torque about some axis.
    """

    mass: float = 0.03
    inertia: ArrayLike = (1.43e-5, 1.43e-5, 2.89e-5)
    frame: Frame = Frame.X
    arm_length: float = 0.043
    rotors: int = 4
    rotor_positions: ArrayLike | None = None
    rotor_directions: ArrayLike | None = None
    thrust_coefficient: float = 2.3e-08
    moment_coefficient: float = 7.8e-10
    motor_time_constant: float = 0.072
    speed_min: float = 0.0
    speed_max: float = 2500.0
    drag: ArrayLike = (0.0, 0.0, 0.0)
    name: str = "custom"
    allocation: np.ndarray = field(init=False, repr=False)
    allocation_inverse: np.ndarray = field(init=False, repr=False)

    def __post_init__(self) -> None:
        for key in ("mass", "arm_length", "thrust_coefficient", "moment_coefficient", "speed_max"):
            object.__setattr__(self, key, positive_scalar(getattr(self, key), key))
        for key in ("motor_time_constant", "speed_min"):
            object.__setattr__(self, key, positive_scalar(getattr(self, key), key, True))
        if self.speed_min >= self.speed_max:
            raise ValueError(
                f"speed_min must be < speed_max ({self.speed_max}), got {self.speed_min}"
            )
        object.__setattr__(self, "inertia", inertia_matrix(self.inertia, "inertia"))
        object.__setattr__(self, "frame", enum_member(Frame, self.frame, "frame"))
        self._set_layout()
        drag = np.asarray(self.drag, dtype=float)
        if drag.shape != (3,) or not np.all(np.isfinite(drag)) or np.any(drag < 0):
            raise ValueError(f"drag must be 3 finite numbers ≥ 0, got {self.drag!r}")
        object.__setattr__(self, "drag", drag)
        self._set_allocation()
        lift = self.rotors * self.thrust_coefficient * self.speed_max**2
        if lift <= self.weight:
            raise ValueError(
                f"speed_max cannot hover: {self.rotors} rotors at {self.speed_max:g} "
                f"rad/s lift {lift:.4g} N, below the weight m·g = "
                f"{self.weight:.4g} N"
            )
        for array in (
            self.inertia,
            self.rotor_positions,
            self.rotor_directions,
            self.drag,
            self.allocation,
            self.allocation_inverse,
        ):
            array.setflags(write=False)

    def _set_layout(self) -> None:
        if self.rotor_positions is None:
            if isinstance(self.rotors, bool) or not isinstance(self.rotors, int | np.integer):
                raise ValueError(f"rotors must be an integer ≥ 4, got {self.rotors!r}")
            if self.rotors < 4:
                raise ValueError(f"rotors must be at least 4, got {self.rotors}")
            positions = frame_positions(self.frame, self.arm_length, int(self.rotors))
        else:
            positions = np.array(self.rotor_positions, dtype=float)
            if positions.ndim != 2 or positions.shape[1] != 3 or positions.shape[0] < 4:
                raise ValueError(
                    "rotor_positions must be a list of n ≥ 4 positions [x, y, z] "
                    f"(m), got shape {positions.shape}"
                )
            if not np.all(np.isfinite(positions)):
                raise ValueError("rotor_positions must be finite")
        n = positions.shape[0]
        object.__setattr__(self, "rotors", n)
        object.__setattr__(self, "rotor_positions", positions)
        if self.rotor_directions is None:
            directions = alternating_directions(n)
        else:
            directions = np.array(self.rotor_directions, dtype=float)
            if directions.shape != (n,) or not np.all(np.abs(directions) == 1.0):
                raise ValueError(
                    f"rotor_directions must be {n} entries, each 1 or -1, got "
                    f"{self.rotor_directions!r}"
                )
        object.__setattr__(self, "rotor_directions", directions)

    def _set_allocation(self) -> None:
        r, d = self.rotor_positions, self.rotor_directions
        a = np.vstack(
            [
                np.ones(self.rotors),
                r[:, 1],
                -r[:, 0],
                d * self.moment_coefficient / self.thrust_coefficient,
            ]
        )
        inverse = np.linalg.pinv(a)
        reach = a @ inverse  # the identity where A has full row rank
        for axis in range(3):
            if abs(reach[axis + 1, axis + 1] - 1.0) > 1e-9:
                key = "rotor_directions" if axis == 2 else "rotor_positions"
                raise ValueError(
                    f"{key} make no torque about body {_AXES[axis]}: the "
                    "allocation matrix is rank-deficient"
                )
        if abs(reach[0, 0] - 1.0) > 1e-9:
            raise ValueError(
                "rotor_positions leave the thrust coupled to the torques: the "
                "allocation matrix is rank-deficient"
            )
        object.__setattr__(self, "allocation", a)
        object.__setattr__(self, "allocation_inverse", inverse)

    @classmethod
    def preset(cls, name: str, **overrides) -> Vehicle:
        """A preset (:data:`PRESETS`) with fields overridden; a new arm length, frame or
        rotor count rebuilds the layout unless positions are given."""
        if name not in PRESETS:
            raise ValueError(f"preset must be one of {', '.join(map(repr, PRESETS))}, got {name!r}")
        return cls(**{**PRESETS[name], "name": name, **overrides})

    @property
    def weight(self) -> float:
        """m·g in N (g = 9.81 m/s², RotorPy's)."""
        return self.mass * GRAVITY

    @property
    def max_thrust(self) -> float:
        """Σ k_η η_max² in N."""
        return self.rotors * self.thrust_coefficient * self.speed_max**2

    def hover_speeds(self) -> np.ndarray:
        """Rotor speeds (n,) in rad/s that give m·g and no torque (through A⁺)."""
        thrusts = self.allocation_inverse @ np.array([self.weight, 0.0, 0.0, 0.0])
        return np.sqrt(np.clip(thrusts, 0.0, None) / self.thrust_coefficient)

    def wrench(self, speeds: ArrayLike) -> tuple[np.ndarray, np.ndarray]:
        """Body thrust (N, shape (...,)) and moment (N·m, shape (..., 3)) at speeds (..., n)."""
        f = self.thrust_coefficient * np.asarray(speeds, dtype=float) ** 2
        out = f @ self.allocation.T
        return out[..., 0], out[..., 1:]

    def as_record(self) -> VehicleRecord:
        """What the compiled loop reads (:data:`VehicleRecord`)."""
        return VehicleRecord(
            mass=float(self.mass),
            inertia=np.ascontiguousarray(self.inertia),
            inertia_inverse=np.linalg.inv(self.inertia),
            positions=np.ascontiguousarray(self.rotor_positions),
            directions=np.ascontiguousarray(self.rotor_directions),
            k_eta=float(self.thrust_coefficient),
            k_m=float(self.moment_coefficient),
            tau_m=float(self.motor_time_constant),
            thrust_min=float(self.thrust_coefficient * self.speed_min**2),
            thrust_max=float(self.thrust_coefficient * self.speed_max**2),
            drag=np.ascontiguousarray(self.drag),
            allocation_inverse=np.ascontiguousarray(self.allocation_inverse),
        )


#: The vehicle as the compiled loop reads it: scalars and C-contiguous arrays.
VehicleRecord = namedtuple(
    "VehicleRecord",
    "mass inertia inertia_inverse positions directions "
    "k_eta k_m tau_m thrust_min thrust_max drag allocation_inverse",
)


@jit
def allocate_thrusts(vehicle, thrust, tau, yaw_low, speed_cmd):
    """Rotor speed commands η_c (rad/s, shape (n,)) for thrust F (N) and torque τ (N·m).

    The rotor thrusts A⁺ (F, τ) are kept within [k_η η_min², k_η η_max²] by
    :func:`prescribed.model.allocation.fit_wrench`, the order of
    :func:`prescribed.model.actuators.allocate`: with ``yaw_low`` the thrust is held,
    then roll, pitch and yaw are added one after another, each scaled down as far as
    needed to fit; then every rotor is clipped. Returns True when the command was
    changed to fit.
    """
    saturated = fit_wrench(
        vehicle.allocation_inverse,
        thrust,
        tau,
        vehicle.thrust_min,
        vehicle.thrust_max,
        yaw_low,
        speed_cmd,
    )
    for i in range(vehicle.allocation_inverse.shape[0]):
        speed_cmd[i] = np.sqrt(speed_cmd[i] / vehicle.k_eta)
    return saturated
