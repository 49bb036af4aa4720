"""PX4's multicopter attitude and rate controllers (mc_att_control, mc_rate_control).

Written from PX4-Autopilot's source, block for block (the blocks are in
:mod:`.px4_blocks` and :mod:`.px4_allocation`):

1. Attitude (src/modules/mc_att_control/AttitudeControl/AttitudeControl.cpp,
   ``AttitudeControl::update``). q and qd from the ZYX Euler angles Θ and Θd;
   the error e_q with tilt priority and the yaw scaled by MC_YAW_WEIGHT
   (:func:`.px4_blocks.attitude_error`); the rate set-point
   ω_sp = K ⊙ e_q + R(q)ᵀ e_z ψ̇d, clipped to ±MC_*RATE_MAX, with
   K = (MC_ROLL_P, MC_PITCH_P, MC_YAW_P / MC_YAW_WEIGHT) as
   ``setProportionalGain`` divides it. Only the yaw rate of the set-point is
   fed forward, about the world z-axis, as PX4 does with ``yawspeed_setpoint``;
   φ̇d and θ̇d are not (PX4's attitude set-point carries no roll or pitch rate).
2. Rates (src/lib/rate_control/rate_control.cpp, ``RateControl::update``):
   c = K_p (ω_sp − ω) + I − K_d ω̇_f + K_ff ω_sp, with K_p, K_i, K_d the
   MC_*RATE_P/I/D times MC_*RATE_K (MulticopterRateControl.cpp) and ω̇_f the
   measured rate's backward difference through PX4's 2nd-order Butterworth
   low-pass at IMU_DGYRO_CUTOFF (src/modules/sensors/vehicle_angular_velocity/
   VehicleAngularVelocity.cpp). The integral I advances by
   i_factor(e) K_i e Δt, clipped to ±MC_*R_INT_LIM, and stops pushing into
   a saturation the allocator reported for the previous torque.
3. Yaw torque low-pass at MC_YAW_TQ_CUTOFF (first-order AlphaFilter,
   MulticopterRateControl.cpp).
4. Allocation (src/modules/control_allocator/, ControlAllocationPseudoInverse.cpp):
   the normalised torque c becomes τ = c ⊙ (N·m per unit) of PX4's
   normalisation for this law's rotors (:mod:`.px4_allocation`), and its
   pseudo-inverse allocation, clipped to the motor range, gives the saturation
   flags of step 2. τ itself is not clipped here; the actuator does that.

Defaults are PX4's parameter defaults, read in PX4-Autopilot's
mc_att_control_params (.c up to v1.15, .yaml on main), mc_rate_control_params
and imu_gyro_parameters: MC_ROLL_P = MC_PITCH_P = 6.5 up to v1.15 and 4.0 on
main (PX4 pull request 24968, merged June 2025); MC_YAW_P = 2.8,
MC_YAW_WEIGHT = 0.4, MC_ROLLRATE_MAX = MC_PITCHRATE_MAX = 220 °/s,
MC_YAWRATE_MAX = 200 °/s; MC_ROLLRATE_P/I/D = MC_PITCHRATE_P/I/D =
0.15/0.2/0.003, MC_YAWRATE_P/I/D = 0.2/0.1/0, all _FF = 0, _K = 1, integrator
limits 0.3; MC_YAW_TQ_CUTOFF = 2 Hz; IMU_DGYRO_CUTOFF = 20 Hz. PX4's
parameters keep PX4's units (°/s, Hz); gains act on normalised torque.

Not modelled: the gyro's own low-pass (IMU_GYRO_CUTOFF) and notch filters on
ω (the simulator's sensor model stands for them), PX4's newer attitude
reference model (MC_REF_FF, default 0, which leaves the law above unchanged),
and the sequential desaturation and airmode of PX4's multicopter allocator
(the flags here come from the plain pseudo-inverse with clipping, as the
rotor actuator allocates).
"""

from __future__ import annotations

import enum
import math
from dataclasses import dataclass, field

import numpy as np

from .._checks import enum_member, positive_scalar
from .._from_plant import from_plant, is_from_plant, resolved
from .._jit import jit
from ..model.quaternion import quaternion_from_euler
from ..model.rotors import GRAVITY
from .law import law
from .px4_allocation import (
    effectiveness,
    hover_command,
    hover_thrust_above_min,
    saturation_flags,
    torque_per_unit,
)
from .px4_blocks import (
    alpha_filter,
    attitude_error,
    body_z_in_world,
    butterworth2_apply,
    butterworth2_coefficients,
    integrator_step,
    quat_conjugate,
)


class PX4Version(enum.Enum):
    """Which PX4 release's defaults a :class:`PX4Attitude` left at its defaults takes."""

    V1_15 = "1.15"  #: MC_ROLL_P = MC_PITCH_P = 6.5
    MAIN = "main"  #: MC_ROLL_P = MC_PITCH_P = 4.0 (since June 2025)


#: MC_ROLL_P and MC_PITCH_P defaults per version, 1/s.
ATTITUDE_P = {PX4Version.V1_15: 6.5, PX4Version.MAIN: 4.0}

# Memory: rate integral (3), previous measured rate (3), D-term filter delays (2 per axis),
# yaw low-pass state, previous time, started flag, saturation flags of the last torque (3).
M_INTEGRAL, M_PREV_RATE, M_DTERM, M_YAW_LPF, M_PREV_T, M_STARTED, M_SATURATION = (
    0, 3, 6, 12, 13, 14, 15)  # fmt: skip

_RATE_FIELDS = ("P", "I", "D", "FF", "K")


@jit(inline="always")
def _rate_axis(i, rate_sp, limit, gains, dt, coefficients, x, memory):
    """``RateControl::update`` on axis i: the normalised torque; advances the memory."""
    kp, ki, kd, kff, k, integrator_limit = gains
    rate_sp = min(max(rate_sp, -limit), limit)
    rate = x[3 + i]
    accel = 0.0
    if dt > 0.0:  # the D-term filter starts from rest on the first sample, as PX4 resets it
        d = M_DTERM + 2 * i
        accel, memory[d], memory[d + 1] = butterworth2_apply(
            coefficients, (rate - memory[M_PREV_RATE + i]) / dt, memory[d], memory[d + 1])
    err = rate_sp - rate
    out = k * kp * err + memory[M_INTEGRAL + i] - k * kd * accel + kff * rate_sp
    memory[M_INTEGRAL + i] = integrator_step(memory[M_INTEGRAL + i], err, k * ki,
                                             integrator_limit, dt, memory[M_SATURATION + i])
    memory[M_PREV_RATE + i] = rate
    return out


@law(memory_size=18)
@dataclass(frozen=True, eq=False)
class PX4Attitude:
    """PX4's attitude P and rate PID, with PX4's parameter names and defaults.

    Parameters
    ----------
    px4_version : PX4Version or str
        ``"main"`` (default) or ``"1.15"``: the defaults of MC_ROLL_P and
        MC_PITCH_P when they are left out (NaN).
    MC_ROLL_P, MC_PITCH_P, MC_YAW_P : float
        Attitude gains, 1/s (rad/s of rate set-point per rad of error).
    MC_YAW_WEIGHT : float
        In [0, 1]: the fraction of the yaw error corrected together with the tilt.
    MC_ROLLRATE_MAX, MC_PITCHRATE_MAX, MC_YAWRATE_MAX : float
        Rate set-point limits, °/s.
    MC_ROLLRATE_P, _I, _D, _FF, _K (and PITCHRATE, YAWRATE) : float
        Rate PID per axis, on normalised torque: P per rad/s, I per rad, D per
        rad/s², FF per rad/s, K a dimensionless factor on P, I and D.
    MC_RR_INT_LIM, MC_PR_INT_LIM, MC_YR_INT_LIM : float
        Integrator limits, normalised torque.
    MC_YAW_TQ_CUTOFF, IMU_DGYRO_CUTOFF : float
        Yaw torque and D-term low-pass cutoffs, Hz (0 disables).
    rotor_arm_length, rotor_lift_coefficient, rotor_drag_coefficient : float
        The rotors of eq. (3) the allocation is normalised for: l (m), c_v
        (N·s²/rad²), c_τ (N·m·s²/rad²). Default: the actuator's rotors (see
        :func:`~prescribed.from_plant`; the default rotors with the ideal actuator).
    rotor_speed_min, rotor_speed_max : float
        Motor-speed range, rad/s.
    vehicle_mass : float
        kg, for the hover thrust m·g the allocation holds; default the rotors'.
    """

    px4_version: PX4Version = field(default=PX4Version.MAIN, metadata={"record": False})
    MC_ROLL_P: float = math.nan
    MC_PITCH_P: float = math.nan
    MC_YAW_P: float = 2.8
    MC_YAW_WEIGHT: float = 0.4
    MC_ROLLRATE_MAX: float = 220.0
    MC_PITCHRATE_MAX: float = 220.0
    MC_YAWRATE_MAX: float = 200.0
    MC_ROLLRATE_P: float = 0.15
    MC_ROLLRATE_I: float = 0.2
    MC_ROLLRATE_D: float = 0.003
    MC_ROLLRATE_FF: float = 0.0
    MC_ROLLRATE_K: float = 1.0
    MC_RR_INT_LIM: float = 0.3
    MC_PITCHRATE_P: float = 0.15
    MC_PITCHRATE_I: float = 0.2
    MC_PITCHRATE_D: float = 0.003
    MC_PITCHRATE_FF: float = 0.0
    MC_PITCHRATE_K: float = 1.0
    MC_PR_INT_LIM: float = 0.3
    MC_YAWRATE_P: float = 0.2
    MC_YAWRATE_I: float = 0.1
    MC_YAWRATE_D: float = 0.0
    MC_YAWRATE_FF: float = 0.0
    MC_YAWRATE_K: float = 1.0
    MC_YR_INT_LIM: float = 0.3
    MC_YAW_TQ_CUTOFF: float = 2.0
    IMU_DGYRO_CUTOFF: float = 20.0
    rotor_arm_length: float = from_plant("arm_length")
    rotor_lift_coefficient: float = from_plant("lift_coefficient")
    rotor_drag_coefficient: float = from_plant("drag_coefficient")
    rotor_speed_min: float = from_plant("speed_min")
    rotor_speed_max: float = from_plant("speed_max")
    vehicle_mass: float = from_plant("mass")

    def __post_init__(self):
        version = enum_member(PX4Version, self.px4_version, "px4_version")
        object.__setattr__(self, "px4_version", version)
        for name in ("MC_ROLL_P", "MC_PITCH_P"):
            if math.isnan(float(getattr(self, name))):
                object.__setattr__(self, name, ATTITUDE_P[version])
        non_negative = ["MC_ROLL_P", "MC_PITCH_P", "MC_YAW_P", "MC_YAW_TQ_CUTOFF",
                        "IMU_DGYRO_CUTOFF", "rotor_speed_min", "MC_RR_INT_LIM", "MC_PR_INT_LIM",
                        "MC_YR_INT_LIM"]  # fmt: skip
        positive = ["MC_ROLLRATE_MAX", "MC_PITCHRATE_MAX", "MC_YAWRATE_MAX", "rotor_arm_length",
                    "rotor_lift_coefficient", "rotor_drag_coefficient", "rotor_speed_max",
                    "vehicle_mass"]  # fmt: skip
        for axis in ("ROLL", "PITCH", "YAW"):
            non_negative += [f"MC_{axis}RATE_{g}" for g in _RATE_FIELDS if g != "K"]
            positive.append(f"MC_{axis}RATE_K")
        for name in non_negative + positive:
            if is_from_plant(getattr(self, name)):  # set when the law is bound to a vehicle
                continue
            value = positive_scalar(getattr(self, name), name, allow_zero=name in non_negative)
            object.__setattr__(self, name, value)
        if self.MC_YAW_WEIGHT != self.MC_YAW_WEIGHT or not 0.0 <= self.MC_YAW_WEIGHT <= 1.0:
            raise ValueError(f"MC_YAW_WEIGHT must be in [0, 1], got {self.MC_YAW_WEIGHT}")
        _check_rotors(*(resolved(getattr(self, name)) for name in (
            "rotor_speed_min", "rotor_speed_max", "rotor_lift_coefficient", "vehicle_mass")))

    @staticmethod
    def torque(t, x, ref, p, memory, tau):
        """PX4's cascade at time t (s); see the module docstring for the blocks."""
        q = quaternion_from_euler(x[0], x[1], x[2])
        qd = quaternion_from_euler(ref[0], ref[1], ref[2])
        e = attitude_error(q, qd, p.MC_YAW_WEIGHT)
        yaw_p = p.MC_YAW_P / p.MC_YAW_WEIGHT if p.MC_YAW_WEIGHT > 1e-4 else p.MC_YAW_P
        yaw_axis = body_z_in_world(quat_conjugate(q))  # the world z-axis in the body frame
        limits = (np.radians(p.MC_ROLLRATE_MAX), np.radians(p.MC_PITCHRATE_MAX),
                  np.radians(p.MC_YAWRATE_MAX))  # fmt: skip
        sp = (p.MC_ROLL_P * e[0] + yaw_axis[0] * ref[5], p.MC_PITCH_P * e[1] + yaw_axis[1] * ref[5],
              yaw_p * e[2] + yaw_axis[2] * ref[5])  # fmt: skip
        started = memory[M_STARTED] != 0.0
        dt = t - memory[M_PREV_T] if started else 0.0
        coefficients = butterworth2_coefficients(1.0 / dt if dt > 0.0 else 0.0,
                                                 p.IMU_DGYRO_CUTOFF)  # fmt: skip
        gains = ((p.MC_ROLLRATE_P, p.MC_ROLLRATE_I, p.MC_ROLLRATE_D, p.MC_ROLLRATE_FF,
                  p.MC_ROLLRATE_K, p.MC_RR_INT_LIM),
                 (p.MC_PITCHRATE_P, p.MC_PITCHRATE_I, p.MC_PITCHRATE_D, p.MC_PITCHRATE_FF,
                  p.MC_PITCHRATE_K, p.MC_PR_INT_LIM),
                 (p.MC_YAWRATE_P, p.MC_YAWRATE_I, p.MC_YAWRATE_D, p.MC_YAWRATE_FF,
                  p.MC_YAWRATE_K, p.MC_YR_INT_LIM))  # fmt: skip
        c0 = _rate_axis(0, sp[0], limits[0], gains[0], dt, coefficients, x, memory)
        c1 = _rate_axis(1, sp[1], limits[1], gains[1], dt, coefficients, x, memory)
        c2 = alpha_filter(memory[M_YAW_LPF], _rate_axis(2, sp[2], limits[2], gains[2], dt,
                                                        coefficients, x, memory), dt,
                          p.MC_YAW_TQ_CUTOFF)  # fmt: skip
        memory[M_YAW_LPF] = c2
        span = p.rotor_speed_max * p.rotor_speed_max - p.rotor_speed_min * p.rotor_speed_min
        b = effectiveness(p.rotor_arm_length, p.rotor_lift_coefficient, p.rotor_drag_coefficient,
                          span)  # fmt: skip
        hover = hover_command(b, hover_thrust_above_min(p.vehicle_mass, p.rotor_lift_coefficient,
                                                        p.rotor_speed_min))  # fmt: skip
        flags = saturation_flags(b, hover, c0, c1, c2)
        per_unit = torque_per_unit(b)
        tau[0], tau[1], tau[2] = c0 * per_unit[0], c1 * per_unit[1], c2 * per_unit[2]
        for i in range(3):
            memory[M_SATURATION + i] = flags[i]
        memory[M_PREV_T] = t
        memory[M_STARTED] = 1.0


def _check_rotors(speed_min, speed_max, lift, mass):
    """Raise ValueError unless the rotors' speed range can hover the mass (kg)."""
    if speed_min >= speed_max:
        raise ValueError(f"rotor_speed_min must be < rotor_speed_max, got "
                         f"{speed_min} ≥ {speed_max}")  # fmt: skip
    hover = hover_thrust_above_min(mass, lift, speed_min)
    if not 0.0 < hover < 4.0 * lift * (speed_max**2 - speed_min**2):
        raise ValueError(f"vehicle_mass must be a mass the rotors can hover: m·g = "
                         f"{mass * GRAVITY:.4g} N is outside their thrust range")
