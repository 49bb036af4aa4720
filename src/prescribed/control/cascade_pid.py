"""PX4-style rate PID with Euler-angle attitude P and full feed-forward; not PX4's controller.

The cascade of PX4's mc_att_control (attitude P) and mc_rate_control (rate
PID), rewritten on Euler angles: the attitude error is Θd − Θ mapped by S⁻¹,
not PX4's quaternion error with tilt priority; the reference rate Θ̇d is fed
forward on every axis, where PX4 feeds forward the yaw rate only; the gains
are converted to rad/s² with a fixed N·m per unit of normalised torque, not
PX4's allocator normalisation; D uses the unfiltered backward difference of
the measured rate. PX4's own controller, block for block, is
:class:`~prescribed.control.px4.PX4Attitude` (kind ``"px4"``). This law is::

    ω_sp = clip(S⁻¹(Θ) (Θ̇d + K_att ⊙ (Θd − Θ)), ±rate_max)
    e_ω  = ω_sp − ω
    u    = K_p e_ω + I − K_d ω̇_meas + K_ff ω_sp            (rad/s²)
    τ    = clip(J u, ±torque_limit)
    I   ← clip(I + i_factor K_i e_ω Δt, ±integrator_limit), i_factor = max(0, 1 − (e_ω/400°/s)²),
          frozen on an axis while τ is clipped in the direction of e_ω (anti-windup).

ω̇_meas is the backward difference of the measured rate (D on measurement).

Default gains are PX4 v1.15's defaults (MC_ROLL_P = MC_PITCH_P = 6.5, MC_YAW_P = 2.8;
MC_ROLLRATE_P/I/D = 0.15/0.2/0.003, MC_YAWRATE_P/I = 0.2/0.1, rate integrator
limits 0.3, rate limits 220 °/s roll/pitch and 200 °/s yaw) converted from
PX4's normalised torque to rad/s² with this project's default rotors and the
paper's inertia: one unit of normalised torque is taken as 4.19 N·m / 0.039 kg·m² =
107 rad/s² in roll and pitch and 1.28 N·m / 0.071 kg·m² = 18 rad/s² in yaw
(single-axis limits of the default rotors; PX4's allocator would give 5.93 and
2.57 N·m, see :func:`~prescribed.control.px4_allocation.torque_per_unit`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .._checks import ArrayField, finite_vector, inertia_matrix, positive_scalar
from .._from_plant import from_plant, is_from_plant
from ..model.attitude import entries, matvec3, rate_matrix_inverse_entries
from .law import law

_RP, _YAW = 4.19 / 0.039, 1.28 / 0.071  # rad/s² per unit of normalised torque

# Memory: the rate integral (3), the previous measured rate (3), the previous time.
M_INTEGRAL, M_PREV_RATE, M_PREV_T = 0, 3, 6


@law(memory_size=7)
@dataclass(frozen=True, eq=False)
class CascadePID:
    """Euler-angle attitude P and rate PID with feed-forward; all gains per axis (roll, pitch, yaw).

    Parameters
    ----------
    attitude_p : array_like, shape (3,)
        Attitude P gain K_att, 1/s.
    rate_p : array_like, shape (3,)
        Rate P gain K_p, 1/s.
    rate_i : array_like, shape (3,)
        Rate I gain K_i, 1/s².
    rate_d : array_like, shape (3,)
        Rate D gain K_d, dimensionless (s · 1/s).
    rate_ff : array_like, shape (3,)
        Feed-forward K_ff on the rate set-point, 1/s.
    integrator_limit : array_like, shape (3,)
        Bound of the rate integral I, rad/s².
    rate_max : array_like, shape (3,)
        Bound of the rate set-point ω_sp, rad/s.
    torque_limit : array_like, shape (3,)
        Assumed actuator limit used for clipping and anti-windup, N·m.
    inertia : array_like, shape (3,) or (3, 3)
        The controller's model of J, kg·m²; default the plant's (see
        :func:`~prescribed.from_plant`).
    """

    attitude_p: ArrayField = (6.5, 6.5, 2.8)
    rate_p: ArrayField = (0.15 * _RP, 0.15 * _RP, 0.2 * _YAW)
    rate_i: ArrayField = (0.2 * _RP, 0.2 * _RP, 0.1 * _YAW)
    rate_d: ArrayField = (0.003 * _RP, 0.003 * _RP, 0.0)
    rate_ff: ArrayField = (0.0, 0.0, 0.0)
    integrator_limit: ArrayField = (0.3 * _RP, 0.3 * _RP, 0.3 * _YAW)
    rate_max: ArrayField = (np.radians(220.0), np.radians(220.0), np.radians(200.0))
    torque_limit: ArrayField = (4.19, 4.19, 1.28)
    inertia: ArrayField = from_plant("inertia")

    def __post_init__(self):
        for name in (
            "attitude_p",
            "rate_p",
            "rate_i",
            "rate_d",
            "rate_ff",
            "integrator_limit",
            "rate_max",
            "torque_limit",
        ):
            v = finite_vector(getattr(self, name), name)
            for x in v:
                positive_scalar(x, name, allow_zero=name not in ("rate_max", "torque_limit"))
            object.__setattr__(self, name, v)
        if not is_from_plant(self.inertia):  # a marker is set when the law is bound
            object.__setattr__(self, "inertia", inertia_matrix(self.inertia, "inertia"))

    @staticmethod
    def torque(t, x, ref, p, memory, tau):
        """The cascade at time t; ``memory`` = (integral (3), previous rate (3), previous t)."""
        s_inv = rate_matrix_inverse_entries(x[0], x[1])
        kp = p.attitude_p
        sp = matvec3(
            s_inv,
            ref[3] + kp[0] * (ref[0] - x[0]),
            ref[4] + kp[1] * (ref[1] - x[1]),
            ref[5] + kp[2] * (ref[2] - x[2]),
        )
        dt = t - memory[M_PREV_T] if t > 0.0 else 0.0  # runs start at t = 0 with zero memory
        u0 = u1 = u2 = 0.0
        for i in range(3):
            rate_sp = min(max(sp[i], -p.rate_max[i]), p.rate_max[i])
            err = rate_sp - x[3 + i]
            accel = 0.0 if dt <= 0.0 else (x[3 + i] - memory[M_PREV_RATE + i]) / dt
            u = (
                p.rate_p[i] * err
                + memory[M_INTEGRAL + i]
                - p.rate_d[i] * accel
                + p.rate_ff[i] * rate_sp
            )
            if i == 0:
                u0 = u
            elif i == 1:
                u1 = u
            else:
                u2 = u
        raw = matvec3(entries(p.inertia), u0, u1, u2)
        for i in range(3):
            lim = p.torque_limit[i]
            tau[i] = min(max(raw[i], -lim), lim)
            rate_sp = min(max(sp[i], -p.rate_max[i]), p.rate_max[i])
            err = rate_sp - x[3 + i]
            pushing = (raw[i] > lim and err > 0.0) or (raw[i] < -lim and err < 0.0)
            if dt > 0.0 and not pushing:
                i_factor = max(0.0, 1.0 - (err / np.radians(400.0)) ** 2)
                integral = memory[M_INTEGRAL + i] + i_factor * p.rate_i[i] * err * dt
                lim_i = p.integrator_limit[i]
                memory[M_INTEGRAL + i] = min(max(integral, -lim_i), lim_i)
            memory[M_PREV_RATE + i] = x[3 + i]
        memory[M_PREV_T] = t
