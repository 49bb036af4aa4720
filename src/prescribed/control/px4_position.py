"""PX4's multicopter position controller (mc_pos_control) as a position controller.

Written from PX4-Autopilot v1.14 (``src/modules/mc_pos_control/``: the
``PositionControl`` class in ``PositionControl/PositionControl.cpp``, the helpers
of ``PositionControl/ControlMath.cpp`` and the loop in
``MulticopterPositionControl.cpp``), block for block, in the world frame of this
package. File and parameter names below are PX4's.

Frames. PX4 works in NED (x north, y east, z down) with an FRD body; here the
world z points up and the body z along the thrust (:mod:`.position`). The map is
the half turn about x, (x, y, z) ↦ (x, −y, −z), for the world and for the body
alike; it keeps norms and cross products, so every horizontal step is PX4's as
written, yaw changes sign (ψ = −ψ_NED) and every vertical quantity changes sign:
PX4's ``thr_sp(2) ≤ −MPC_THR_MAX`` is ``thr_z ≥ MPC_THR_MAX`` here, up is positive
and the thrust set-point points up. Thrust is normalised as in PX4 (1 = the
vehicle's largest collective thrust, ``max_thrust`` N here) and u₁ = ‖thr‖ · max_thrust.

One call at time t (s), with r_d, ṙ_d, r̈_d and ψ_d of the trajectory:

1. Δt = clip(t − t_prev, 2 ms, 40 ms), as ``MulticopterPositionControl::Run``
   takes it (its first Δt, with no previous sample, is the 40 ms clamp).
2. Velocity derivative v̇ (``BlockDerivative`` at MPC_VELD_LP): the backward
   difference of v low-passed by ``BlockLowPass``, s ← a d + (1 − a) s with
   a = b/(1 + b), b = 2π f_c Δt; zero at the first call.
3. Position P (``_positionControl``): v_sp,p = k_p ∘ (r_d − p) with
   k_p = (MPC_XY_P, MPC_XY_P, MPC_Z_P); v_sp = ṙ_d + v_sp,p, its horizontal part
   limited to MPC_XY_VEL_MAX giving v_sp,p priority over the feed-forward
   (``ControlMath::constrainXY``), its vertical part clipped to
   [−MPC_Z_VEL_MAX_DN, MPC_Z_VEL_MAX_UP].
4. Velocity PID (``_velocityControl``): the vertical integral clipped to ±g;
   e = v_sp − v; a_sp = r̈_d + k_v ∘ e + I − k_d ∘ v̇ (MPC_*_VEL_P/I/D_ACC, in
   m/s² per m/s, per m and per m/s²).
5. Thrust from acceleration (``_accelerationControl``): the thrust axis
   b₃ = (a_x, a_y, g + a_z)/‖·‖ (with MPC_ACC_DECOUPLE, PX4's default, the a_z
   is left out: (a_x, a_y, g)), tilted at most MPC_TILTMAX_AIR from e₃
   (``ControlMath::limitTilt``); the vertical thrust that the hover thrust T_h
   (MPC_THR_HOVER) makes of a_z, T_z = T_h (g + a_z)/g, projected on b₃ and
   kept ≥ MPC_THR_MIN: thr = b₃ max(T_z / b₃,z, MPC_THR_MIN).
6. Anti-windup and limits (``_velocityControl``): e_z = 0 when the thrust sits
   at a vertical limit with e_z pushing further (thr_z ≤ MPC_THR_MIN and
   e_z ≤ 0, or thr_z ≥ MPC_THR_MAX and e_z ≥ 0); thr_z ≤ √(MPC_THR_MAX² −
   min(‖thr_xy‖, MPC_THR_XY_MARG)²) (vertical first, with a horizontal margin);
   ‖thr_xy‖ ≤ √(MPC_THR_MAX² − thr_z²); tracking anti-windup horizontally
   (Rundqwist 1990): when the acceleration the limited thrust makes,
   a_xy,made = thr_xy g / T_h, is shorter than a_sp,xy,
   e_xy ← e_xy − (2 / MPC_XY_VEL_P_ACC)(a_sp,xy − a_xy,made). Then
   I ← I + k_i ∘ e Δt.
7. Attitude (``ControlMath::bodyzToAttitude``): b₃ = thr/‖thr‖,
   b₁ = y_C × b₃ / ‖·‖ with y_C = (−sin ψ_d, cos ψ_d, 0) (negated when b₃
   points down; (0, 0, −1) when b₃ is horizontal), b₂ = b₃ × b₁, and Θd the ZYX
   angles of R_d = [b₁ b₂ b₃]; its yaw is ψ_d exactly.

PX4's set-point carries no roll or pitch rate. ``derivatives`` chooses what
Θ̇d and Θ̈d hold:

- ``"filter"`` (default): Θd passes through a critically damped second-order
  command filter, Θ̈_f = ω_f² (Θd − Θ_f) − 2 ω_f Θ̇_f, ω_f = ``filter_frequency``
  (50 rad/s, the natural frequency of PX4's own attitude reference model,
  MC_REF_W_N, on main). Each call advances the filter exactly over the time
  since the last one with the previous Θd held (zero-order hold; the angle
  errors wrapped to (−π, π]) and writes Θ_f, Θ̇_f and Θ̈_f = ω_f²(Θd − Θ_f) −
  2 ω_f Θ̇_f: the law's reference and the exact derivatives of the path Θ_f
  follows until the next call. It starts at rest at the first Θd.
- ``"zero"``: PX4's own attitude set-point, Θd unfiltered, with Θ̇d =
  (0, 0, ψ̇_d) and Θ̈d = (0, 0, ψ̈_d) of the trajectory (PX4's
  ``yaw_sp_move_rate``; what :class:`~prescribed.control.px4.PX4Attitude`
  reads).

ω_d (``out[10:13]``) is W(Θ)Θ̇ of what is written, p = φ̇ − sin θ ψ̇,
q = cos φ θ̇ + sin φ cos θ ψ̇, r = −sin φ θ̇ + cos φ cos θ ψ̇.

Defaults are PX4 v1.14's parameter defaults (``multicopter_position_control_*
_params.c``): MPC_XY_P = 0.95 and MPC_Z_P = 1 (1/s); MPC_XY_VEL_P_ACC = 1.8,
MPC_XY_VEL_I_ACC = 0.4, MPC_XY_VEL_D_ACC = 0.2, MPC_Z_VEL_P_ACC = 4,
MPC_Z_VEL_I_ACC = 2, MPC_Z_VEL_D_ACC = 0; MPC_XY_VEL_MAX = 12 m/s,
MPC_Z_VEL_MAX_UP = 3 m/s, MPC_Z_VEL_MAX_DN = 1.5 m/s; MPC_TILTMAX_AIR = 45°
(held in rad here, π/4); MPC_THR_MIN = 0.12, MPC_THR_MAX = 1, MPC_THR_HOVER = 0.5,
MPC_THR_XY_MARG = 0.3, MPC_ACC_DECOUPLE = 1, MPC_VELD_LP = 5 Hz. A flight
scenario sets MPC_THR_HOVER to the vehicle's m·g / max_thrust unless given: what
PX4's hover-thrust estimator (MPC_USE_HTE = 1) converges to. g is the plant's
9.81 m/s² (PX4's CONSTANTS_ONE_G is 9.80665), so that hovering on target
commands m·g exactly.

Not modelled: PX4's trajectory generators (the flight task's jerk-limited
set-points; the trajectory's r_d, ṙ_d, r̈_d are the set-points), the hover thrust
estimator itself, takeoff and landing logic, and the NaN set-points by which PX4
switches axes off.
"""

from __future__ import annotations

import enum
import math
from dataclasses import dataclass

import numpy as np

from .._checks import enum_member, positive_scalar
from .._jit import jit
from ..blocks.layout import enum_code
from ..model.rotors import GRAVITY
from .position import position

#: The position loop's Δt clamp, s (MulticopterPositionControl::Run).
DT_MIN, DT_MAX = 0.002, 0.04
#: PX4's smallest collective thrust, which keeps a thrust direction (setThrustLimits).
THRUST_FLOOR = 1e-3

# Memory: velocity integral I (3, m/s²), previous velocity (3), filtered velocity
# derivative (3), previous call's time, calls so far (0, 1, then 2), command filter: angle
# Θ_f (3), rate Θ̇_f (3), the Θd it holds (3).
M_INTEGRAL, M_PREV_VEL, M_VEL_DOT, M_PREV_T, M_CALLS = 0, 3, 6, 9, 10
M_ANGLE, M_RATE, M_INPUT = 11, 14, 17
MEMORY_SIZE = 20


class Derivatives(enum.Enum):
    """What PX4Position writes as Θ̇d and Θ̈d (see the module docstring)."""

    FILTER = "filter"  #: Θd through the second-order command filter, with its derivatives
    ZERO = "zero"  #: PX4's set-point: no roll or pitch rate, the trajectory's yaw rate


_FILTER = enum_code(Derivatives.FILTER)


@jit(inline="always")
def constrain_xy(v0x, v0y, v1x, v1y, limit):
    """``ControlMath::constrainXY``: v0 + v1 with norm ≤ ``limit``, v0 first (m/s)."""
    sx, sy = v0x + v1x, v0y + v1y
    if np.hypot(sx, sy) <= limit:
        return sx, sy
    n0 = np.hypot(v0x, v0y)
    if n0 >= limit:
        return v0x / n0 * limit, v0y / n0 * limit
    if np.hypot(v1x - v0x, v1y - v0y) < 0.001:
        return v0x / n0 * limit, v0y / n0 * limit
    n1 = np.hypot(v1x, v1y)
    if n0 < 0.001:
        return v1x / n1 * limit, v1y / n1 * limit
    ux, uy = v1x / n1, v1y / n1
    m = ux * v0x + uy * v0y
    c = v0x * v0x + v0y * v0y - limit * limit
    s = -m + np.sqrt(m * m - c)
    return v0x + ux * s, v0y + uy * s


@jit(inline="always")
def limit_tilt(bx, by, bz, max_angle):
    """``ControlMath::limitTilt`` against e₃: the unit vector b tilted at most ``max_angle``
    (rad) from e₃."""
    dot = min(1.0, max(-1.0, bz))
    angle = min(np.arccos(dot), max_angle)
    rx, ry = bx, by  # the rejection b − (b·e₃) e₃
    if rx * rx + ry * ry < 1.1920929e-07:  # FLT_EPSILON: exactly parallel
        rx = 1.0
    n = np.hypot(rx, ry)
    s = np.sin(angle)
    return s * rx / n, s * ry / n, np.cos(angle)


@jit(inline="always")
def body_z_to_euler(b3x, b3y, b3z, yaw):
    """``ControlMath::bodyzToAttitude`` in this frame: ZYX (φ, θ, ψ) of R_d = [b₁ b₂ b₃]."""
    n = np.sqrt(b3x * b3x + b3y * b3y + b3z * b3z)
    if n * n < 1.1920929e-07:
        b3x, b3y, b3z, n = 0.0, 0.0, 1.0, 1.0
    b3x, b3y, b3z = b3x / n, b3y / n, b3z / n
    ycx, ycy = -np.sin(yaw), np.cos(yaw)
    b1x, b1y, b1z = ycy * b3z, -ycx * b3z, ycx * b3y - ycy * b3x  # y_C × b₃
    if b3z < 0.0:
        b1x, b1y, b1z = -b1x, -b1y, -b1z
    if abs(b3z) < 1e-6:
        b1x, b1y, b1z = 0.0, 0.0, -1.0
    m = np.sqrt(b1x * b1x + b1y * b1y + b1z * b1z)
    b1x, b1y, b1z = b1x / m, b1y / m, b1z / m
    b2z = b3x * b1y - b3y * b1x  # (b₃ × b₁)_z
    phi = np.arctan2(b2z, b3z)
    theta = -np.arcsin(min(1.0, max(-1.0, b1z)))
    psi = np.arctan2(b1y, b1x)
    return phi, theta, psi


@jit(inline="always")
def _wrap(angle):
    """angle in (−π, π]."""
    return angle - 2.0 * np.pi * np.ceil((angle - np.pi) / (2.0 * np.pi))


@jit(inline="always")
def body_rate(phi, theta, phi_d, theta_d, psi_d):
    """ω = W(Θ) Θ̇ for ZYX angles (rad, rad/s)."""
    sp, cp = np.sin(phi), np.cos(phi)
    st, ct = np.sin(theta), np.cos(theta)
    return phi_d - st * psi_d, cp * theta_d + sp * ct * psi_d, -sp * theta_d + cp * ct * psi_d


@jit(inline="always")
def _filter_axis(i, target, step, w, memory):
    """Advance axis i of the command filter over ``step`` s with the held input, then take
    ``target`` as its input; returns (Θ_f, Θ̇_f, Θ̈_f)."""
    held = memory[M_INPUT + i]
    e0 = _wrap(memory[M_ANGLE + i] - held)
    r0 = memory[M_RATE + i]
    b = r0 + w * e0
    decay = np.exp(-w * step)
    angle = _wrap(held + (e0 + b * step) * decay)
    rate = (r0 - w * b * step) * decay
    memory[M_ANGLE + i], memory[M_RATE + i], memory[M_INPUT + i] = angle, rate, target
    return angle, rate, w * w * _wrap(target - angle) - 2.0 * w * rate


@position(memory_size=MEMORY_SIZE)
@dataclass(frozen=True, eq=False)
class PX4Position:
    """PX4's position and velocity loops with PX4's parameter names and defaults.

    See the module docstring for the blocks, the frame and the version.

    Parameters
    ----------
    MPC_XY_P, MPC_Z_P : float
        Position gains, (m/s) per m, ≥ 0.
    MPC_XY_VEL_P_ACC, MPC_XY_VEL_I_ACC, MPC_XY_VEL_D_ACC : float
        Horizontal velocity PID: m/s² per m/s (> 0), per m and per m/s² (≥ 0).
    MPC_Z_VEL_P_ACC, MPC_Z_VEL_I_ACC, MPC_Z_VEL_D_ACC : float
        The vertical velocity PID, in the same units (≥ 0).
    MPC_XY_VEL_MAX, MPC_Z_VEL_MAX_UP, MPC_Z_VEL_MAX_DN : float
        Velocity set-point limits, m/s (> 0).
    MPC_TILTMAX_AIR : float
        Largest tilt of the thrust axis from the vertical, rad, in (0, π/2]
        (PX4 takes degrees: 45° is π/4).
    MPC_THR_MIN, MPC_THR_MAX : float
        Collective thrust limits as fractions of ``max_thrust``, 0 ≤ min < max ≤ 1.
    MPC_THR_HOVER : float
        The hover thrust T_h, a fraction of ``max_thrust`` in [0.05, 0.9] (PX4's clamp),
        between MPC_THR_MIN and MPC_THR_MAX.
    MPC_THR_XY_MARG : float
        Horizontal thrust kept when the vertical thrust saturates, in [0, MPC_THR_MAX].
    MPC_ACC_DECOUPLE : bool
        True: the thrust axis ignores the vertical acceleration set-point.
    MPC_VELD_LP : float
        Velocity-derivative low-pass cutoff, Hz (≥ 0; 0 holds the derivative at zero).
    max_thrust : float
        The vehicle's largest collective thrust, N (a scenario sets it to the vehicle's).
    derivatives : Derivatives or str
        ``"filter"`` (default) or ``"zero"``, see the module docstring.
    filter_frequency : float
        ω_f of the command filter, rad/s (> 0).
    """

    MPC_XY_P: float = 0.95
    MPC_Z_P: float = 1.0
    MPC_XY_VEL_P_ACC: float = 1.8
    MPC_XY_VEL_I_ACC: float = 0.4
    MPC_XY_VEL_D_ACC: float = 0.2
    MPC_Z_VEL_P_ACC: float = 4.0
    MPC_Z_VEL_I_ACC: float = 2.0
    MPC_Z_VEL_D_ACC: float = 0.0
    MPC_XY_VEL_MAX: float = 12.0
    MPC_Z_VEL_MAX_UP: float = 3.0
    MPC_Z_VEL_MAX_DN: float = 1.5
    MPC_TILTMAX_AIR: float = math.pi / 4
    MPC_THR_MIN: float = 0.12
    MPC_THR_MAX: float = 1.0
    MPC_THR_HOVER: float = 0.5
    MPC_THR_XY_MARG: float = 0.3
    MPC_ACC_DECOUPLE: bool = True
    MPC_VELD_LP: float = 5.0
    max_thrust: float = 0.575
    derivatives: Derivatives = Derivatives.FILTER
    filter_frequency: float = 50.0

    def __post_init__(self) -> None:
        non_negative = (
            "MPC_XY_P",
            "MPC_Z_P",
            "MPC_XY_VEL_I_ACC",
            "MPC_XY_VEL_D_ACC",
            "MPC_Z_VEL_P_ACC",
            "MPC_Z_VEL_I_ACC",
            "MPC_Z_VEL_D_ACC",
            "MPC_THR_MIN",
            "MPC_THR_XY_MARG",
            "MPC_VELD_LP",
        )
        positive = (
            "MPC_XY_VEL_P_ACC",
            "MPC_XY_VEL_MAX",
            "MPC_Z_VEL_MAX_UP",
            "MPC_Z_VEL_MAX_DN",
            "MPC_TILTMAX_AIR",
            "MPC_THR_MAX",
            "MPC_THR_HOVER",
            "max_thrust",
            "filter_frequency",
        )
        for name in non_negative + positive:
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(
                value, int | float | np.floating | np.integer
            ):
                raise ValueError(f"{name} must be a number, got {value!r}")
            object.__setattr__(self, name, positive_scalar(value, name, name in non_negative))
        if not isinstance(self.MPC_ACC_DECOUPLE, bool | np.bool_):
            raise ValueError(
                f"MPC_ACC_DECOUPLE must be true or false, got {self.MPC_ACC_DECOUPLE!r}"
            )
        object.__setattr__(self, "MPC_ACC_DECOUPLE", bool(self.MPC_ACC_DECOUPLE))
        object.__setattr__(
            self, "derivatives", enum_member(Derivatives, self.derivatives, "derivatives")
        )
        if self.MPC_TILTMAX_AIR > math.pi / 2:
            raise ValueError(
                f"MPC_TILTMAX_AIR must be in (0, π/2] rad, got "
                f"{self.MPC_TILTMAX_AIR!r} (PX4's 45° is {math.pi / 4:.6f} rad)"
            )
        if self.MPC_THR_MAX > 1.0:
            raise ValueError(
                f"MPC_THR_MAX must be at most 1 (a fraction of max_thrust), got "
                f"{self.MPC_THR_MAX!r}"
            )
        if self.MPC_THR_MIN >= self.MPC_THR_MAX:
            raise ValueError(
                f"MPC_THR_MIN must be below MPC_THR_MAX ({self.MPC_THR_MAX:g}), "
                f"got {self.MPC_THR_MIN!r}"
            )
        if not 0.05 <= self.MPC_THR_HOVER <= 0.9:
            raise ValueError(
                f"MPC_THR_HOVER must be in [0.05, 0.9] (PX4's clamp), got {self.MPC_THR_HOVER:.4g}"
            )
        if not self.MPC_THR_MIN < self.MPC_THR_HOVER < self.MPC_THR_MAX:
            raise ValueError(
                f"MPC_THR_HOVER must lie between MPC_THR_MIN "
                f"({self.MPC_THR_MIN:g}) and MPC_THR_MAX ({self.MPC_THR_MAX:g}) "
                f"for the vehicle to hover, got {self.MPC_THR_HOVER:.4g}"
            )
        if self.MPC_THR_XY_MARG > self.MPC_THR_MAX:
            raise ValueError(
                f"MPC_THR_XY_MARG must be at most MPC_THR_MAX "
                f"({self.MPC_THR_MAX:g}), got {self.MPC_THR_XY_MARG!r}"
            )

    @staticmethod
    def command(t, state, traj, p, memory, out):
        """u₁, Θd, Θ̇d, Θ̈d and ω_d into ``out`` (13,); see the module docstring."""
        g = GRAVITY
        calls = memory[M_CALLS]
        step = t - memory[M_PREV_T]
        dt = min(max(step, DT_MIN), DT_MAX) if calls > 0.0 else DT_MAX
        # 2. the velocity derivative
        b = 2.0 * np.pi * p.MPC_VELD_LP * dt
        a = b / (1.0 + b)
        for i in range(3):
            if calls > 0.0:
                slope = (state[3 + i] - memory[M_PREV_VEL + i]) / dt
                memory[M_VEL_DOT + i] = a * slope + (1.0 - a) * memory[M_VEL_DOT + i]
            else:
                memory[M_VEL_DOT + i] = 0.0
            memory[M_PREV_VEL + i] = state[3 + i]
        # 3. position P, velocity set-point and its limits
        kp = (p.MPC_XY_P, p.MPC_XY_P, p.MPC_Z_P)
        vp = (
            kp[0] * (traj[0] - state[0]),
            kp[1] * (traj[1] - state[1]),
            kp[2] * (traj[2] - state[2]),
        )
        vx, vy = constrain_xy(vp[0], vp[1], traj[3], traj[4], p.MPC_XY_VEL_MAX)
        vz = min(max(vp[2] + traj[5], -p.MPC_Z_VEL_MAX_DN), p.MPC_Z_VEL_MAX_UP)
        # 4. velocity PID
        memory[M_INTEGRAL + 2] = min(max(memory[M_INTEGRAL + 2], -g), g)
        e = [vx - state[3], vy - state[4], vz - state[5]]
        kv = (p.MPC_XY_VEL_P_ACC, p.MPC_XY_VEL_P_ACC, p.MPC_Z_VEL_P_ACC)
        kd = (p.MPC_XY_VEL_D_ACC, p.MPC_XY_VEL_D_ACC, p.MPC_Z_VEL_D_ACC)
        ki = (p.MPC_XY_VEL_I_ACC, p.MPC_XY_VEL_I_ACC, p.MPC_Z_VEL_I_ACC)
        acc = [
            traj[6 + i] + kv[i] * e[i] + memory[M_INTEGRAL + i] - kd[i] * memory[M_VEL_DOT + i]
            for i in range(3)
        ]
        # 5. thrust from acceleration
        lift = g if p.MPC_ACC_DECOUPLE else g + acc[2]
        n = np.sqrt(acc[0] * acc[0] + acc[1] * acc[1] + lift * lift)
        bx, by, bz = limit_tilt(acc[0] / n, acc[1] / n, lift / n, p.MPC_TILTMAX_AIR)
        thr_min = max(p.MPC_THR_MIN, THRUST_FLOOR)
        thr_max = p.MPC_THR_MAX
        collective = max(p.MPC_THR_HOVER * (g + acc[2]) / g / bz, thr_min)
        tx, ty, tz = bx * collective, by * collective, bz * collective
        # 6. anti-windup and thrust limits
        if (tz <= thr_min and e[2] <= 0.0) or (tz >= thr_max and e[2] >= 0.0):
            e[2] = 0.0
        xy = np.hypot(tx, ty)
        margin = min(xy, p.MPC_THR_XY_MARG)
        tz = min(tz, np.sqrt(max(thr_max * thr_max - margin * margin, 0.0)))
        room = thr_max * thr_max - tz * tz
        xy_max = np.sqrt(room) if room > 0.0 else 0.0
        if xy > xy_max:
            tx, ty = tx / xy * xy_max, ty / xy * xy_max
        made_x, made_y = tx * g / p.MPC_THR_HOVER, ty * g / p.MPC_THR_HOVER
        if acc[0] * acc[0] + acc[1] * acc[1] > made_x * made_x + made_y * made_y:
            arw = 2.0 / p.MPC_XY_VEL_P_ACC
            e[0] -= arw * (acc[0] - made_x)
            e[1] -= arw * (acc[1] - made_y)
        for i in range(3):
            memory[M_INTEGRAL + i] += e[i] * ki[i] * dt
        # 7. attitude set-point and thrust
        norm = np.sqrt(tx * tx + ty * ty + tz * tz)
        out[0] = norm * p.max_thrust
        phi, theta, psi = body_z_to_euler(tx, ty, tz, traj[15])
        if p.derivatives == _FILTER:
            w = p.filter_frequency
            if calls == 0.0:  # start at rest at the first set-point
                for i, angle in enumerate((phi, theta, psi)):
                    memory[M_ANGLE + i], memory[M_RATE + i] = angle, 0.0
                    memory[M_INPUT + i] = angle
            hold = max(step, 0.0) if calls > 0.0 else 0.0
            out[1], out[4], out[7] = _filter_axis(0, phi, hold, w, memory)
            out[2], out[5], out[8] = _filter_axis(1, theta, hold, w, memory)
            out[3], out[6], out[9] = _filter_axis(2, psi, hold, w, memory)
        else:
            out[1], out[2], out[3] = phi, theta, psi
            out[4], out[5], out[6] = 0.0, 0.0, traj[16]
            out[7], out[8], out[9] = 0.0, 0.0, traj[17]
        out[10], out[11], out[12] = body_rate(out[1], out[2], out[4], out[5], out[6])
        memory[M_PREV_T] = t
        memory[M_CALLS] = min(calls + 1.0, 2.0)


__all__ = ["Derivatives", "PX4Position", "body_z_to_euler", "constrain_xy", "limit_tilt"]
