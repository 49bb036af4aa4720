"""The trajectory protocol: a position and yaw path with its derivatives, called by pointer.

A trajectory is a frozen dataclass registered with :func:`trajectory`, with a
staticmethod::

    evaluate(t, p, out)

that writes, at time ``t`` (s), the flat outputs of a multirotor and their
derivatives into ``out`` (18,), world frame, z up:

============  =====================  ==========
``out``       quantity               unit
============  =====================  ==========
``[0:3]``     position r             m
``[3:6]``     velocity ṙ             m/s
``[6:9]``     acceleration r̈         m/s²
``[9:12]``    jerk r⃛                m/s³
``[12:15]``   snap r⁽⁴⁾              m/s⁴
``[15]``      yaw ψ                  rad
``[16]``      yaw rate ψ̇             rad/s
``[17]``      yaw acceleration ψ̈     rad/s²
============  =====================  ==========

``p`` is the record of the dataclass fields (:mod:`prescribed.blocks.layout`).
Like references, trajectories are blocks (:mod:`prescribed.blocks`): compiled
with Numba on first use (``compiled=False`` runs them as Python), cached on
disk, and called by a loop through one C entry point (:data:`call_trajectory`).

Built-in trajectories: :class:`Hover`, :class:`Circle`, :class:`Lissajous`,
:class:`CsvTrajectory` and :class:`~prescribed.model.min_snap.MinimumSnap`.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .._checks import ArrayField, finite_vector, positive_scalar
from ..blocks.compile import CompiledBlock
from ..blocks.entry import RECORD
from ..blocks.spec import BlockSpec, Protocol

#: The trajectory protocol: ``evaluate(t, p, out)``, ``out`` of 18 floats (see the module).
TRAJECTORY = Protocol("trajectory", "evaluate", (("p", RECORD), ("out", 18)), outputs=("out",))

#: The C signature of a trajectory's entry point: void(double t, void* p, double* out).
ENTRY_TYPE = TRAJECTORY.entry_type

#: Slices of ``out`` by quantity.
POSITION, VELOCITY, ACCELERATION, JERK, SNAP = (slice(3 * k, 3 * k + 3) for k in range(5))
YAW, YAW_RATE, YAW_ACCELERATION = 15, 16, 17


@dataclass(frozen=True)
class TrajectorySpec(BlockSpec):
    """How a trajectory class was registered (``compiled``: Numba or plain Python)."""


def trajectory(cls=None, *, compiled: bool = True):
    """Register a frozen dataclass with an ``evaluate(t, p, out)`` staticmethod as a trajectory.

    The class gains ``__call__(t)`` (unless it has one), which evaluates it through
    its entry point at an array of times and returns shape ``np.shape(t) + (18,)``.

    Raises
    ------
    TypeError
        If the class is not a frozen dataclass or has no suitable ``evaluate``.
    """

    def register(target):
        TRAJECTORY.register(target, TrajectorySpec(compiled=bool(compiled)))
        if "__call__" not in target.__dict__:
            target.__call__ = _samples
        return target

    return register if cls is None else register(cls)


def _samples(self, t):
    """The 18 outputs at times ``t`` (s), shape ``np.shape(t) + (18,)``."""
    return TRAJECTORY.sample(compiled_trajectory(self), self, t)


def require_trajectory(obj):
    """Return ``obj`` if it is a registered trajectory instance, else a TypeError naming the fix."""
    if TRAJECTORY.is_block(obj):
        return obj
    raise TypeError(
        "trajectory must be an instance of a class registered with @trajectory "
        f"(Hover, Circle, Lissajous, MinimumSnap, CsvTrajectory), got "
        f"{type(obj).__name__}"
    )


def compiled_trajectory(obj) -> CompiledBlock:
    """The compiled entry point of trajectory ``obj`` (compiled on first use, then reused)."""
    return TRAJECTORY.compile(require_trajectory(obj))


def evaluate(obj, t) -> np.ndarray:
    """The 18 outputs of trajectory ``obj`` at time ``t`` (s) through its entry point."""
    return _samples(obj, float(t))


#: Call the trajectory entry point at ``address`` from compiled code:
#: ``call_trajectory(address, t, p, out)``, ``p`` the record as uint8, ``out`` 18 floats.
call_trajectory = TRAJECTORY.call


def _finite_scalar(value, name: str) -> float:
    try:
        x = float(value)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be a number, got {value!r}") from None
    if not np.isfinite(x):
        raise ValueError(f"{name} must be finite, got {value!r}")
    return x


@trajectory
@dataclass(frozen=True, eq=False)
class Hover:
    """Hold ``position`` (m, shape (3,)) at yaw ``yaw`` (rad); every derivative is zero."""

    position: ArrayField = (0.0, 0.0, 0.0)
    yaw: float = 0.0

    def __post_init__(self) -> None:
        object.__setattr__(self, "position", finite_vector(self.position, "position"))
        object.__setattr__(self, "yaw", _finite_scalar(self.yaw, "yaw"))

    @staticmethod
    def evaluate(t, p, out):
        """r = position, ψ = yaw, all derivatives zero, into ``out`` (18,)."""
        for i in range(18):
            out[i] = 0.0
        for i in range(3):
            out[i] = p.position[i]
        out[15] = p.yaw


@trajectory
@dataclass(frozen=True, eq=False)
class Circle:
    """A horizontal circle at constant speed: x = cx + r cos ωt, y = cy + r sin ωt, z = cz.

    ω = 2π·frequency (rad/s), counter-clockwise seen from above (z up), starting
    at (cx + r, cy, cz) at t = 0. This is RotorPy's
    ``ThreeDCircularTraj(center, radius=[r, r, 0], freq=[f, f, 0])``, whose yaw
    is held at 0 rad (its default, ``yaw_bool=False``): ψ here is the constant
    ``yaw``, a rotation about the world z axis measured from x towards y.

    Parameters
    ----------
    center : array_like, shape (3,)
        Centre (cx, cy, cz), m.
    radius : float
        r, m (≥ 0).
    frequency : float
        Laps per second f, Hz.
    yaw : float
        ψ, rad.
    """

    center: ArrayField = (0.0, 0.0, 0.0)
    radius: float = 1.0
    frequency: float = 0.2
    yaw: float = 0.0

    def __post_init__(self) -> None:
        object.__setattr__(self, "center", finite_vector(self.center, "center"))
        object.__setattr__(self, "radius", positive_scalar(self.radius, "radius", True))
        object.__setattr__(self, "frequency", _finite_scalar(self.frequency, "frequency"))
        object.__setattr__(self, "yaw", _finite_scalar(self.yaw, "yaw"))

    @staticmethod
    def evaluate(t, p, out):
        """r and its derivatives to snap, ψ, into ``out`` (18,)."""
        w = 2.0 * np.pi * p.frequency
        x, y = p.radius * np.cos(w * t), p.radius * np.sin(w * t)
        for k in range(5):
            out[3 * k] = x
            out[3 * k + 1] = y
            out[3 * k + 2] = 0.0
            x, y = -w * y, w * x  # d/dt (x, y) = ω·(−y, x) about the centre
        for i in range(3):
            out[i] += p.center[i]
        out[15] = p.yaw
        out[16] = 0.0
        out[17] = 0.0


@trajectory
@dataclass(frozen=True, eq=False)
class Lissajous:
    """A Lissajous curve: r_i = c_i + A_i sin(2π f_i t + φ_i) per axis, c = (0, 0, height).

    The default, x at 0.1 Hz and y at 0.2 Hz, is a figure of eight at 1 m height.

    Parameters
    ----------
    amplitude : array_like, shape (3,)
        A per axis, m.
    frequency : array_like, shape (3,)
        f per axis, Hz.
    phase : array_like, shape (3,)
        φ per axis, rad.
    height : float
        z of the centre, m.
    yaw : float
        ψ, held constant, rad.
    """

    amplitude: ArrayField = (1.0, 0.5, 0.0)
    frequency: ArrayField = (0.1, 0.2, 0.0)
    phase: ArrayField = (0.0, 0.0, 0.0)
    height: float = 1.0
    yaw: float = 0.0

    def __post_init__(self) -> None:
        for name in ("amplitude", "frequency", "phase"):
            object.__setattr__(self, name, finite_vector(getattr(self, name), name))
        object.__setattr__(self, "height", _finite_scalar(self.height, "height"))
        object.__setattr__(self, "yaw", _finite_scalar(self.yaw, "yaw"))

    @staticmethod
    def evaluate(t, p, out):
        """r and its derivatives to snap, ψ, into ``out`` (18,)."""
        for i in range(3):
            w = 2.0 * np.pi * p.frequency[i]
            arg = w * t + p.phase[i]
            value, rate = p.amplitude[i] * np.sin(arg), p.amplitude[i] * np.cos(arg)
            for k in range(5):  # d/dt (sin, cos) = ω·(cos, −sin)
                out[3 * k + i] = value
                value, rate = w * rate, -w * value
        out[2] += p.height
        out[15] = p.yaw
        out[16] = 0.0
        out[17] = 0.0


__all__ = [
    "TRAJECTORY",
    "Circle",
    "Hover",
    "Lissajous",
    "call_trajectory",
    "compiled_trajectory",
    "evaluate",
    "require_trajectory",
    "trajectory",
]
