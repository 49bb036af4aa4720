"""PX4's multicopter attitude and rate controllers (mc_att_control, mc_rate_control).

Written from PX4-Autopilot's source, block for block (the blocks are in
:mod:`.px4_blocks` and :mod:`.px4_allocation`), for two versions: ``main``
(read at the merge of pull request 27255, June 2026) and ``1.15`` (the
release/1.15 branch). File names below are PX4's; where the two versions differ,
both are given.

1. Attitude reference model (main only; AttitudeControl.cpp,
   ``setAttitudeSetpoint`` and ``propagateReferenceModel``). The P law tracks a
   reference attitude q_ref that follows q_d through a critically damped
   second-order model of natural frequency MC_REF_W_N
   (:func:`.px4_blocks.reference_model_step`), snapped to q_d on the first call
   and whenever Δt ≤ 0. MC_REF_FF (default 0) scales, and MC_REF_FF_MAX clips, only
   the model's error-driven rate ω_c fed forward; even at MC_REF_FF = 0 the P law
   tracks q_ref, not q_d. PX4 has no off switch (``setRefModelFrequency`` clamps
   ω_n ≥ 0.1 rad/s); here MC_REF_W_N = 0 removes the model, which is what 1.15 does.
2. Attitude P (src/modules/mc_att_control/AttitudeControl/AttitudeControl.cpp,
   ``AttitudeControl::update``). q from the ZYX Euler angles Θ, the set-point q_s
   (q_ref on main, q_d on 1.15); the error e_q with tilt priority and the yaw
   scaled by MC_YAW_WEIGHT (:func:`.px4_blocks.attitude_error`); the rate
   set-point ω_sp = K ⊙ e_q + (yaw feed-forward), clipped to ±MC_*RATE_MAX, with
   K = (MC_ROLL_P, MC_PITCH_P, MC_YAW_P / MC_YAW_WEIGHT) as
   ``setProportionalGain`` divides it. Only the yaw rate ψ̇d of the set-point is
   fed forward, about the world z-axis, as PX4 does with ``yawspeed_setpoint``
   (on main through the model's ω_cmd, rotated by q⁻¹ ⊗ q_ref); φ̇d and θ̇d are
   not (PX4's attitude set-point carries no roll or pitch rate).
3. Gyro (src/modules/sensors/vehicle_angular_velocity/VehicleAngularVelocity.cpp):
   the measured rate through PX4's second-order Butterworth low-pass at
   IMU_GYRO_CUTOFF (``LowPassFilter2p``, 40 Hz, 0 disables), and the D-term's
   angular acceleration, the backward difference of that filtered rate through a
   first-order ``AlphaFilter`` at IMU_DGYRO_CUTOFF (20 Hz on main, 30 Hz on 1.15;
   the parameter's help text says 2nd-order Butterworth, the code is first-order
   since 2021, and the code is followed). Both filters start at rest at the first
   sample (``ResetFilters``). The sample rate is the rate at which the law is
   called; PX4 runs this loop at IMU_GYRO_RATEMAX = 400 Hz by default
   (``scenarios/px4-400hz-rotors.toml``).
4. Rates (src/lib/rate_control/rate_control.cpp, ``RateControl::update``):
   c = K_p (ω_sp − ω_f) + I − K_d ω̇_f + K_ff ω_sp, with K_p, K_i, K_d the
   MC_*RATE_P/I/D times MC_*RATE_K (MulticopterRateControl.cpp). The integral I
   advances by i_factor(e) K_i e Δt after the torque is formed, clipped to
   ±MC_*R_INT_LIM, and stops pushing into a saturation the allocator reported for
   the previous torque. Δt = clip(t − t_prev, 0.125 ms, 20 ms) as
   ``MulticopterRateControl::Run`` takes it; with ``_last_run = 0`` at start its
   first Δt is the 20 ms clamp, so the first call already integrates and filters.
5. Yaw torque low-pass at MC_YAW_TQ_CUTOFF (first-order AlphaFilter with the rate
   loop's Δt, MulticopterRateControl.cpp; 2 Hz on main, absent on 1.15, where the
   default is 0, a pass-through).
6. Allocation (src/modules/control_allocator/, ControlAllocationPseudoInverse.cpp):
   the normalised torque c becomes τ = c ⊙ (N·m per unit) of PX4's
   normalisation for this law's rotors (:mod:`.px4_allocation`), and its
   pseudo-inverse allocation, clipped to the motor range, gives the saturation
   flags of step 4. τ itself is not clipped here; the actuator does that.

Defaults are PX4's parameter defaults, read in PX4-Autopilot's
mc_att_control_params (.c up to v1.15, .yaml on main), mc_rate_control_params
and imu_gyro_parameters: MC_ROLL_P = MC_PITCH_P = 6.5 up to v1.15 and 4.0 on
main (PX4 pull request 24968, merged June 2025); MC_YAW_P = 2.8,
MC_YAW_WEIGHT = 0.4, MC_ROLLRATE_MAX = MC_PITCHRATE_MAX = 220 °/s,
MC_YAWRATE_MAX = 200 °/s; MC_ROLLRATE_P/I/D = MC_PITCHRATE_P/I/D =
0.15/0.2/0.003, MC_YAWRATE_P/I/D = 0.2/0.1/0, all _FF = 0, _K = 1, integrator
limits 0.3; MC_YAW_TQ_CUTOFF = 2 Hz (main); IMU_GYRO_CUTOFF = 40 Hz;
IMU_DGYRO_CUTOFF = 20 Hz on main (30 Hz on 1.15); MC_REF_W_N = 50 rad/s,
MC_REF_FF = 0, MC_REF_FF_MAX = 100 °/s (main). PX4's parameters keep PX4's
units (°/s, Hz); gains act on normalised torque.

Not modelled: the notch filters on ω (the simulator's sensor model stands for
the rest of the gyro), and the sequential desaturation and airmode of PX4's
multicopter allocator (the flags here come from the plain pseudo-inverse with
clipping, as the rotor actuator allocates).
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
    angular_acceleration,
    attitude_error,
    body_z_in_world,
    butterworth2_apply,
    butterworth2_coefficients,
    butterworth2_steady_delay,
    integrator_step,
    quat_conjugate,
    quat_multiply,
    quat_rotate,
    reference_model_step,
)


class PX4Version(enum.Enum):
    """Which PX4 release's defaults a :class:`PX4Attitude` left at its defaults takes."""

    V1_15 = "1.15"  #: MC_ROLL_P = MC_PITCH_P = 6.5, no reference model or yaw torque filter
    MAIN = "main"  #: MC_ROLL_P = MC_PITCH_P = 4.0 (since June 2025), the reference model


#: The defaults that differ between versions, for the fields left at NaN (gains 1/s, cutoffs
#: Hz, MC_REF_W_N rad/s; 0 for what a version does not have).
VERSION_DEFAULTS = {
    PX4Version.V1_15: {
        "MC_ROLL_P": 6.5,
        "MC_PITCH_P": 6.5,
        "IMU_DGYRO_CUTOFF": 30.0,
        "MC_YAW_TQ_CUTOFF": 0.0,
        "MC_REF_W_N": 0.0,
    },
    PX4Version.MAIN: {
        "MC_ROLL_P": 4.0,
        "MC_PITCH_P": 4.0,
        "IMU_DGYRO_CUTOFF": 20.0,
        "MC_YAW_TQ_CUTOFF": 2.0,
        "MC_REF_W_N": 50.0,
    },
}
#: The rate loop's Δt clamp, s (MulticopterRateControl::Run).
RATE_DT_MIN, RATE_DT_MAX = 0.000125, 0.02
#: The gyro's Δt clamp, s (VehicleAngularVelocity::Run, without a FIFO).
GYRO_DT_MIN, GYRO_DT_MAX = 0.00002, 0.02
#: The reference model's lowest natural frequency, rad/s (setRefModelFrequency).
REF_W_N_MIN = 0.1

# Memory: rate integral (3), previous filtered rate (3), D-term filter state (3), gyro
# low-pass delays (2 per axis), yaw low-pass state, previous time, calls so far (0, 1, then 2),
# saturation flags of the last torque (3), reference attitude q_ref (4), the reference model's
# rate correction ω_c (3) and commanded rate ω_cmd (3).
M_INTEGRAL, M_PREV_RATE, M_DTERM, M_GYRO, M_YAW_LPF, M_PREV_T, M_CALLS, M_SATURATION = (
    0,
    3,
    6,
    9,
    15,
    16,
    17,
    18,
)
M_Q_REF, M_CORRECTION, M_COMMAND = 21, 25, 28
MEMORY_SIZE = 31

_RATE_FIELDS = ("P", "I", "D", "FF", "K")


@jit(inline="always")
def _rate_axis(i, rate_sp, limit, gains, dt, rate, accel, memory):
    """``RateControl::update`` on axis i, with the filtered rate and its filtered slope: the
    normalised torque; advances the integral (rate loop Δt, s)."""
    kp, ki, kd, kff, k, integrator_limit = gains
    rate_sp = min(max(rate_sp, -limit), limit)
    err = rate_sp - rate
    out = k * kp * err + memory[M_INTEGRAL + i] - k * kd * accel + kff * rate_sp
    memory[M_INTEGRAL + i] = integrator_step(
        memory[M_INTEGRAL + i], err, k * ki, integrator_limit, dt, memory[M_SATURATION + i]
    )
    return out


@jit(inline="always")
def _clipped(value, limit):
    """value clipped to ±limit, or value itself when limit ≤ 0."""
    return min(max(value, -limit), limit) if limit > 0.0 else value


@jit(inline="always")
def _gyro(i, x, calls, dt, cutoff, memory):
    """Axis i of the measured rate through the gyro low-pass, and its slope through the D-term
    filter (rad/s, rad/s²); both rest at the first sample. Advances their memory."""
    g = M_GYRO + 2 * i
    if calls == 0:
        memory[M_PREV_RATE + i] = x[3 + i]
        memory[M_DTERM + i] = 0.0
        return x[3 + i], 0.0
    coefficients = butterworth2_coefficients(1.0 / dt, cutoff[0])
    if calls == 1:  # the first rate: the delays set at rest at the first sample
        memory[g] = butterworth2_steady_delay(coefficients, memory[M_PREV_RATE + i])
        memory[g + 1] = memory[g]
    rate, memory[g], memory[g + 1] = butterworth2_apply(
        coefficients, x[3 + i], memory[g], memory[g + 1]
    )
    accel = angular_acceleration(rate, memory[M_PREV_RATE + i], memory[M_DTERM + i], dt, cutoff[1])
    memory[M_DTERM + i] = accel
    memory[M_PREV_RATE + i] = rate
    return rate, accel


@law(memory_size=MEMORY_SIZE)
@dataclass(frozen=True, eq=False)
class PX4Attitude:
    """PX4's attitude P and rate PID, with PX4's parameter names and defaults.

    Parameters
    ----------
    px4_version : PX4Version or str
        ``"main"`` (default) or ``"1.15"``: the defaults of the fields that
        differ between them (MC_ROLL_P, MC_PITCH_P, IMU_DGYRO_CUTOFF,
        MC_YAW_TQ_CUTOFF, MC_REF_W_N) when they are left out (NaN).
    MC_ROLL_P, MC_PITCH_P, MC_YAW_P : float
        Attitude gains, 1/s (rad/s of rate set-point per rad of error).
    MC_YAW_WEIGHT : float
        In [0, 1]: the fraction of the yaw error corrected together with the tilt.
    MC_ROLLRATE_MAX, MC_PITCHRATE_MAX, MC_YAWRATE_MAX : float
        Rate set-point limits, °/s.
    MC_ROLLRATE_P, MC_ROLLRATE_I, MC_ROLLRATE_D, MC_ROLLRATE_FF, MC_ROLLRATE_K : float
        Roll-rate PID, on normalised torque: P per rad/s, I per rad, D per
        rad/s², FF per rad/s, K a dimensionless factor on P, I and D.
    MC_PITCHRATE_P, MC_PITCHRATE_I, MC_PITCHRATE_D, MC_PITCHRATE_FF, MC_PITCHRATE_K : float
        The pitch-rate PID, in the same units.
    MC_YAWRATE_P, MC_YAWRATE_I, MC_YAWRATE_D, MC_YAWRATE_FF, MC_YAWRATE_K : float
        The yaw-rate PID, in the same units.
    MC_RR_INT_LIM, MC_PR_INT_LIM, MC_YR_INT_LIM : float
        Integrator limits, normalised torque.
    MC_YAW_TQ_CUTOFF, IMU_GYRO_CUTOFF, IMU_DGYRO_CUTOFF : float
        Yaw torque, gyro and D-term low-pass cutoffs, Hz (0 disables).
    MC_REF_W_N : float
        The attitude reference model's natural frequency, rad/s (main: 50,
        clamped to ≥ 0.1 as PX4 does; 0 removes the model, as on 1.15).
    MC_REF_FF, MC_REF_FF_MAX : float
        The gain in [0, 1] on the model's error-driven rate fed forward, and its
        per-axis limit, °/s (0: no limit).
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
    MC_YAW_TQ_CUTOFF: float = math.nan
    IMU_GYRO_CUTOFF: float = 40.0
    IMU_DGYRO_CUTOFF: float = math.nan
    MC_REF_W_N: float = math.nan
    MC_REF_FF: float = 0.0
    MC_REF_FF_MAX: float = 100.0
    rotor_arm_length: float = from_plant("arm_length")
    rotor_lift_coefficient: float = from_plant("lift_coefficient")
    rotor_drag_coefficient: float = from_plant("drag_coefficient")
    rotor_speed_min: float = from_plant("speed_min")
    rotor_speed_max: float = from_plant("speed_max")
    vehicle_mass: float = from_plant("mass")

    def __post_init__(self):
        version = enum_member(PX4Version, self.px4_version, "px4_version")
        object.__setattr__(self, "px4_version", version)
        for name, value in VERSION_DEFAULTS[version].items():
            if math.isnan(float(getattr(self, name))):
                object.__setattr__(self, name, value)
        non_negative = [
            "MC_ROLL_P",
            "MC_PITCH_P",
            "MC_YAW_P",
            "MC_YAW_TQ_CUTOFF",
            "IMU_GYRO_CUTOFF",
            "IMU_DGYRO_CUTOFF",
            "MC_REF_W_N",
            "MC_REF_FF_MAX",
            "rotor_speed_min",
            "MC_RR_INT_LIM",
            "MC_PR_INT_LIM",
            "MC_YR_INT_LIM",
        ]
        positive = [
            "MC_ROLLRATE_MAX",
            "MC_PITCHRATE_MAX",
            "MC_YAWRATE_MAX",
            "rotor_arm_length",
            "rotor_lift_coefficient",
            "rotor_drag_coefficient",
            "rotor_speed_max",
            "vehicle_mass",
        ]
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
        if self.MC_REF_FF != self.MC_REF_FF or not 0.0 <= self.MC_REF_FF <= 1.0:
            raise ValueError(f"MC_REF_FF must be in [0, 1], got {self.MC_REF_FF}")
        _check_rotors(
            *(
                resolved(getattr(self, name))
                for name in (
                    "rotor_speed_min",
                    "rotor_speed_max",
                    "rotor_lift_coefficient",
                    "vehicle_mass",
                )
            )
        )

    @staticmethod
    def torque(t, x, ref, p, memory, tau):
        """PX4's cascade at time t (s); see the module docstring for the blocks."""
        calls = memory[M_CALLS]
        step = t - memory[M_PREV_T]  # the set-point's and the gyro's Δt (s)
        dt = min(max(step, RATE_DT_MIN), RATE_DT_MAX) if calls > 0.0 else RATE_DT_MAX
        q = quaternion_from_euler(x[0], x[1], x[2])
        qd = quaternion_from_euler(ref[0], ref[1], ref[2])
        q_s = qd
        feed = (0.0, 0.0, 0.0)  # the rate fed forward, body frame (rad/s)
        if p.MC_REF_W_N > 0.0:
            q_ref = (memory[M_Q_REF], memory[M_Q_REF + 1], memory[M_Q_REF + 2], memory[M_Q_REF + 3])
            correction = (memory[M_CORRECTION], memory[M_CORRECTION + 1], memory[M_CORRECTION + 2])
            command = (0.0, 0.0, 0.0)
            if calls > 0.0 and step > 0.0:
                q_ref, correction, command = reference_model_step(
                    q_ref, correction, qd, ref[5], max(p.MC_REF_W_N, REF_W_N_MIN), step
                )
            else:  # the first set-point (or Δt ≤ 0) snaps the model to it
                q_ref, correction = qd, (0.0, 0.0, 0.0)
            for i in range(4):
                memory[M_Q_REF + i] = q_ref[i]
            for i in range(3):
                memory[M_CORRECTION + i] = correction[i]
                memory[M_COMMAND + i] = command[i]
            q_s = q_ref
            q_rel = quat_multiply(quat_conjugate(q), q_ref)
            cmd = quat_rotate(q_rel, command)
            ff = quat_rotate(q_rel, correction)
            ff_max = np.radians(p.MC_REF_FF_MAX)
            feed = (
                cmd[0] + _clipped(p.MC_REF_FF * ff[0], ff_max),
                cmd[1] + _clipped(p.MC_REF_FF * ff[1], ff_max),
                cmd[2] + _clipped(p.MC_REF_FF * ff[2], ff_max),
            )
        else:  # 1.15: the yaw rate about the world z-axis, in the body frame
            yaw_axis = body_z_in_world(quat_conjugate(q))
            feed = (yaw_axis[0] * ref[5], yaw_axis[1] * ref[5], yaw_axis[2] * ref[5])
        e = attitude_error(q, q_s, p.MC_YAW_WEIGHT)
        yaw_p = p.MC_YAW_P / p.MC_YAW_WEIGHT if p.MC_YAW_WEIGHT > 1e-4 else p.MC_YAW_P
        limits = (
            np.radians(p.MC_ROLLRATE_MAX),
            np.radians(p.MC_PITCHRATE_MAX),
            np.radians(p.MC_YAWRATE_MAX),
        )
        sp = (p.MC_ROLL_P * e[0] + feed[0], p.MC_PITCH_P * e[1] + feed[1], yaw_p * e[2] + feed[2])
        gyro_dt = min(max(step, GYRO_DT_MIN), GYRO_DT_MAX)
        cutoff = (p.IMU_GYRO_CUTOFF, p.IMU_DGYRO_CUTOFF)
        w0, a0 = _gyro(0, x, calls, gyro_dt, cutoff, memory)
        w1, a1 = _gyro(1, x, calls, gyro_dt, cutoff, memory)
        w2, a2 = _gyro(2, x, calls, gyro_dt, cutoff, memory)
        gains = (
            (
                p.MC_ROLLRATE_P,
                p.MC_ROLLRATE_I,
                p.MC_ROLLRATE_D,
                p.MC_ROLLRATE_FF,
                p.MC_ROLLRATE_K,
                p.MC_RR_INT_LIM,
            ),
            (
                p.MC_PITCHRATE_P,
                p.MC_PITCHRATE_I,
                p.MC_PITCHRATE_D,
                p.MC_PITCHRATE_FF,
                p.MC_PITCHRATE_K,
                p.MC_PR_INT_LIM,
            ),
            (
                p.MC_YAWRATE_P,
                p.MC_YAWRATE_I,
                p.MC_YAWRATE_D,
                p.MC_YAWRATE_FF,
                p.MC_YAWRATE_K,
                p.MC_YR_INT_LIM,
            ),
        )
        c0 = _rate_axis(0, sp[0], limits[0], gains[0], dt, w0, a0, memory)
        c1 = _rate_axis(1, sp[1], limits[1], gains[1], dt, w1, a1, memory)
        c2 = alpha_filter(
            memory[M_YAW_LPF],
            _rate_axis(2, sp[2], limits[2], gains[2], dt, w2, a2, memory),
            dt,
            p.MC_YAW_TQ_CUTOFF,
        )
        memory[M_YAW_LPF] = c2
        span = p.rotor_speed_max * p.rotor_speed_max - p.rotor_speed_min * p.rotor_speed_min
        b = effectiveness(
            p.rotor_arm_length, p.rotor_lift_coefficient, p.rotor_drag_coefficient, span
        )
        hover = hover_command(
            b, hover_thrust_above_min(p.vehicle_mass, p.rotor_lift_coefficient, p.rotor_speed_min)
        )
        flags = saturation_flags(b, hover, c0, c1, c2)
        per_unit = torque_per_unit(b)
        tau[0], tau[1], tau[2] = c0 * per_unit[0], c1 * per_unit[1], c2 * per_unit[2]
        for i in range(3):
            memory[M_SATURATION + i] = flags[i]
        memory[M_PREV_T] = t
        memory[M_CALLS] = min(calls + 1.0, 2.0)


def _check_rotors(speed_min, speed_max, lift, mass):
    """Raise ValueError unless the rotors' speed range can hover the mass (kg)."""
    if speed_min >= speed_max:
        raise ValueError(
            f"rotor_speed_min must be < rotor_speed_max, got {speed_min} ≥ {speed_max}"
        )
    hover = hover_thrust_above_min(mass, lift, speed_min)
    if not 0.0 < hover < 4.0 * lift * (speed_max**2 - speed_min**2):
        raise ValueError(
            f"vehicle_mass must be a mass the rotors can hover: m·g = "
            f"{mass * GRAVITY:.4g} N is outside their thrust range"
        )
