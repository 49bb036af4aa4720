"""The position-controller protocol and Lee's SE(3) position loop (RotorPy's ``SE3Control``).

A position controller is a frozen dataclass registered with :func:`position`,
with a staticmethod::

    command(t, state, traj, p, memory, out)

``state`` (13,) is the vehicle's (p, v, q, ω): world position (m), world
velocity (m/s), the quaternion q = (w, x, y, z) body to world and body rates
(rad/s); ``traj`` (18,) the trajectory's outputs at t
(:mod:`prescribed.model.trajectories`); ``p`` the record of the dataclass fields;
``memory`` the controller's state (integrators, filters, previous samples),
shape (memory_size,), declared with ``@position(memory_size=k)`` as a law
declares its own, zero at the start of every run and kept between calls (the
loop calls the controller only at its own rate). It writes ``out`` (13,):

==========  ==============================================  =======
``out``     quantity                                        unit
==========  ==============================================  =======
``[0]``     collective thrust u₁                            N
``[1:4]``   desired attitude Θd, ZYX Euler                  rad
``[4:7]``   Θ̇d                                              rad/s
``[7:10]``  Θ̈d                                              rad/s²
``[10:13]`` desired body rate ω_d of the desired frame       rad/s
==========  ==============================================  =======

``out[1:10]`` is the attitude law's ``ref`` (:mod:`prescribed.control.law`).

:class:`SE3Position` is Lee, Leok and McClamroch (2010), eqs. (15)-(17), as
RotorPy 3.0.0 writes it (``rotorpy/controllers/quadrotor_control.py``)::

    F_des = m (−k_p ∘ e_p − k_d ∘ e_v + r̈_d + g e₃),   e_p = p − r_d, e_v = v − ṙ_d
    b₃d = F_des / ‖F_des‖,   c₁ = (cos ψ_d, sin ψ_d, 0)
    b₂d = b₃d × c₁ / ‖b₃d × c₁‖,   b₁d = b₂d × b₃d,   R_d = [b₁d b₂d b₃d]
    u₁ = F_des · R e₃

Θ̇d, Θ̈d and ω_d come from differential flatness: R_d is differentiated exactly
along the trajectory with the feedback part of F_des held, Ḟ_des = m r⃛_d and
F̈_des = m r⁽⁴⁾_d (jerk and snap), with ψ̇_d, ψ̈_d. For u = c/‖c‖,
u̇ = (ċ − (u·ċ) u)/‖c‖ and ü = (c̈ − n̈ u − 2 ṅ u̇)/‖c‖, ṅ = u·ċ,
n̈ = u̇·ċ + u·c̈, applied to b₃d (c = F_des) and b₂d (c = b₃d × c₁); then
ḃ₁d = ḃ₂d × b₃d + b₂d × ḃ₃d and likewise b̈₁d. With R_ij = (b_j)_i,
φ = atan2(R₃₂, R₃₃), θ = −asin R₃₁, ψ = atan2(R₂₁, R₁₁) are differentiated in
closed form (d/dt atan2(y, x) = (x ẏ − y ẋ)/(x² + y²)), and
ω_d = (b₃d·ḃ₂d, b₁d·ḃ₃d, b₂d·ḃ₁d) = vee(R_dᵀ Ṙ_d). On the trajectory (zero
position and velocity error) these are the exact derivatives of Θd(t).

``yaw_rate = "trajectory"`` instead writes the trajectory's ψ̇_d and ψ̈_d as the
third entries of Θ̇d and Θ̈d: with the attitude law's ``rate_feedforward =
"yaw-only"`` the law then damps towards RotorPy's ω_des = (0, 0, ψ̇_d) exactly
(the yaw rate of Lee's frame differs from ψ̇_d where the frame tilts).
"""

from __future__ import annotations

import ctypes
import enum
from dataclasses import dataclass

import numpy as np

from .._checks import ArrayField, enum_member, finite_vector, positive_scalar
from .._jit import jit
from ..blocks.compile import CompiledBlock
from ..blocks.entry import MEMORY, RECORD
from ..blocks.layout import enum_code
from ..blocks.spec import BlockSpec, Protocol
from ..model.rotors import GRAVITY

#: The position-controller protocol: ``command(t, state, traj, p, memory, out)``.
POSITION = Protocol(
    "position",
    "command",
    (("state", 13), ("traj", 18), ("p", RECORD), ("memory", MEMORY), ("out", 13)),
    outputs=("out",),
)

#: The C signature of a position controller's entry point.
ENTRY_TYPE = POSITION.entry_type

#: Slices of ``out``.
THRUST, ATTITUDE_REF, BODY_RATE = 0, slice(1, 10), slice(10, 13)


@dataclass(frozen=True)
class PositionSpec(BlockSpec):
    """How a position controller class was registered."""


def position(cls=None, *, memory_size: int = 0, compiled: bool = True):
    """Register a frozen dataclass with a ``command(t, state, traj, p, memory, out)``
    staticmethod as a position controller.

    Parameters
    ----------
    memory_size : int
        Floats of state the controller keeps between calls, zero at the start of a run.
    compiled : bool
        False runs ``command`` as plain Python.

    Raises
    ------
    TypeError
        If the class is not a frozen dataclass or has no suitable ``command``.
    """
    if isinstance(memory_size, bool) or not isinstance(memory_size, int) or memory_size < 0:
        raise TypeError(f"memory_size must be an integer ≥ 0, got {memory_size!r}")

    def register(target):
        return POSITION.register(
            target, PositionSpec(memory_size=memory_size, compiled=bool(compiled))
        )

    return register if cls is None else register(cls)


def require_position(obj):
    """Return ``obj`` if it is a registered position controller, else a TypeError."""
    if POSITION.is_block(obj):
        return obj
    raise TypeError(
        "position controller must be an instance of a class registered with "
        f"@position (SE3Position, PX4Position), got {type(obj).__name__}"
    )


def compiled_position(obj) -> CompiledBlock:
    """The compiled entry point of position controller ``obj``."""
    return POSITION.compile(require_position(obj))


def command(obj, t, state, traj, memory=None) -> np.ndarray:
    """``out`` (13,) of position controller ``obj`` at time t through its entry point.

    ``memory`` (float64, C-contiguous, the class's ``memory_size`` entries) is the controller's
    state, advanced in place; None: a fresh memory of zeros (the first call of a run).
    """
    compiled = compiled_position(obj)
    row = compiled.layout.row(obj)
    size = compiled.memory_size
    if memory is None:
        memory = np.zeros(size)
    elif not (
        isinstance(memory, np.ndarray)
        and memory.dtype == np.float64
        and memory.shape == (size,)
        and memory.flags.c_contiguous
    ):
        raise ValueError(f"memory must be a C-contiguous float64 array of shape ({size},)")
    arrays = [np.ascontiguousarray(state, dtype=float), np.ascontiguousarray(traj, dtype=float)]
    out = np.zeros(13)
    scratch = memory if size else np.zeros(1)
    ENTRY_TYPE(compiled.address)(
        float(t),
        ctypes.c_void_p(arrays[0].ctypes.data),
        ctypes.c_void_p(arrays[1].ctypes.data),
        ctypes.c_void_p(row.ctypes.data),
        ctypes.c_void_p(scratch.ctypes.data),
        ctypes.c_void_p(out.ctypes.data),
    )
    compiled.raise_errors()
    return out


#: Call a position controller's entry point from compiled code:
#: ``call_position(address, t, state, traj, p, memory, out)``.
call_position = POSITION.call


@jit(inline="always")
def _cross(a, b):
    return (a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0])


@jit(inline="always")
def _dot(a, b):
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]


@jit(inline="always")
def _combine(ka, a, kb, b, kc, c):
    """ka a + kb b + kc c of 3-tuples."""
    return (
        ka * a[0] + kb * b[0] + kc * c[0],
        ka * a[1] + kb * b[1] + kc * c[1],
        ka * a[2] + kb * b[2] + kc * c[2],
    )


@jit(inline="always")
def unit_derivatives(c, cd, cdd):
    """u = c/‖c‖ and its first two derivatives from those of c (3-tuples)."""
    n = np.sqrt(_dot(c, c))
    u = (c[0] / n, c[1] / n, c[2] / n)
    nd = _dot(u, cd)
    ud = _combine(1.0 / n, cd, -nd / n, u, 0.0, u)
    ndd = _dot(ud, cd) + _dot(u, cdd)
    udd = _combine(1.0 / n, cdd, -ndd / n, u, -2.0 * nd / n, ud)
    return u, ud, udd


@jit(inline="always")
def _atan2_derivatives(y, yd, ydd, x, xd, xdd):
    d = x * x + y * y
    num = x * yd - y * xd
    rate = num / d
    acc = ((x * ydd - y * xdd) * d - num * 2.0 * (x * xd + y * yd)) / (d * d)
    return np.arctan2(y, x), rate, acc


@jit(inline="always")
def desired_frame(force, force_d, force_dd, yaw, yaw_d, yaw_dd, out):
    """Lee's R_d of ``force`` (N) and yaw ψ_d (rad), with flatness derivatives; writes
    ``out[0:9]`` = Θd, Θ̇d, Θ̈d and ``out[9:12]`` = ω_d (see the module docstring)."""
    b3, b3d, b3dd = unit_derivatives(force, force_d, force_dd)
    cy, sy = np.cos(yaw), np.sin(yaw)
    c1 = (cy, sy, 0.0)
    c1d = (-sy * yaw_d, cy * yaw_d, 0.0)
    c1dd = (-sy * yaw_dd - cy * yaw_d * yaw_d, cy * yaw_dd - sy * yaw_d * yaw_d, 0.0)
    c = _cross(b3, c1)
    cd = _combine(1.0, _cross(b3d, c1), 1.0, _cross(b3, c1d), 0.0, c)
    cdd = _combine(1.0, _cross(b3dd, c1), 2.0, _cross(b3d, c1d), 1.0, _cross(b3, c1dd))
    b2, b2d, b2dd = unit_derivatives(c, cd, cdd)
    b1 = _cross(b2, b3)
    b1d = _combine(1.0, _cross(b2d, b3), 1.0, _cross(b2, b3d), 0.0, b1)
    b1dd = _combine(1.0, _cross(b2dd, b3), 2.0, _cross(b2d, b3d), 1.0, _cross(b2, b3dd))
    out[0], out[3], out[6] = _atan2_derivatives(b2[2], b2d[2], b2dd[2], b3[2], b3d[2], b3dd[2])
    s, sd, sdd = b1[2], b1d[2], b1dd[2]
    cos_theta = np.sqrt(max(1.0 - s * s, 0.0))
    out[1] = -np.arcsin(min(1.0, max(-1.0, s)))
    out[4] = -sd / cos_theta
    out[7] = -(sdd / cos_theta + s * sd * sd / cos_theta**3)
    out[2], out[5], out[8] = _atan2_derivatives(b1[1], b1d[1], b1dd[1], b1[0], b1d[0], b1dd[0])
    out[9], out[10], out[11] = _dot(b3, b2d), _dot(b1, b3d), _dot(b2, b1d)


class YawRate(enum.Enum):
    """What the third entries of Θ̇d and Θ̈d hold."""

    FRAME = "frame"  #: the ZYX yaw rate and acceleration of R_d (flatness)
    TRAJECTORY = "trajectory"  #: the trajectory's ψ̇_d and ψ̈_d (RotorPy's ω_des)


_TRAJECTORY_YAW = enum_code(YawRate.TRAJECTORY)


@position
@dataclass(frozen=True, eq=False)
class SE3Position:
    """Lee's geometric position loop (RotorPy's ``SE3Control``), see the module docstring.

    Parameters
    ----------
    kp : array_like, shape (3,)
        Position gains k_p, 1/s² per world axis; RotorPy's (6.5, 6.5, 15).
    kd : array_like, shape (3,)
        Velocity gains k_d, 1/s; RotorPy's (4, 4, 9).
    mass : float
        The controller's model of m, kg (a scenario sets it to the vehicle's unless given).
    yaw_rate : YawRate or str
        ``"frame"`` (default) or ``"trajectory"``, see the module docstring.
    """

    kp: ArrayField = (6.5, 6.5, 15.0)
    kd: ArrayField = (4.0, 4.0, 9.0)
    mass: float = 0.03
    yaw_rate: YawRate = YawRate.FRAME

    def __post_init__(self) -> None:
        for name in ("kp", "kd"):
            value = finite_vector(getattr(self, name), name)
            if np.any(value < 0):
                raise ValueError(f"{name} must be ≥ 0, got {value.tolist()}")
            object.__setattr__(self, name, value)
        object.__setattr__(self, "mass", positive_scalar(self.mass, "mass"))
        object.__setattr__(self, "yaw_rate", enum_member(YawRate, self.yaw_rate, "yaw_rate"))

    @staticmethod
    def command(t, state, traj, p, memory, out):
        """u₁, Θd, Θ̇d, Θ̈d and ω_d into ``out`` (13,); keeps no memory."""
        m = p.mass
        f = (
            m * (-p.kp[0] * (state[0] - traj[0]) - p.kd[0] * (state[3] - traj[3]) + traj[6]),
            m * (-p.kp[1] * (state[1] - traj[1]) - p.kd[1] * (state[4] - traj[4]) + traj[7]),
            m
            * (
                -p.kp[2] * (state[2] - traj[2]) - p.kd[2] * (state[5] - traj[5]) + traj[8] + GRAVITY
            ),
        )
        fd = (m * traj[9], m * traj[10], m * traj[11])
        fdd = (m * traj[12], m * traj[13], m * traj[14])
        w, x, y, z = state[6], state[7], state[8], state[9]
        b3 = (2.0 * (x * z + w * y), 2.0 * (y * z - w * x), 1.0 - 2.0 * (x * x + y * y))
        out[0] = f[0] * b3[0] + f[1] * b3[1] + f[2] * b3[2]
        desired_frame(f, fd, fdd, traj[15], traj[16], traj[17], out[1:])
        if p.yaw_rate == _TRAJECTORY_YAW:
            out[6], out[9] = traj[16], traj[17]
