"""The blocks of PX4's multicopter attitude and rate controllers, as compiled pure functions.

Each function is one block of :class:`~prescribed.control.px4.PX4Attitude`,
written from PX4-Autopilot's source (file paths in each docstring; the
versions read are listed in :mod:`prescribed.control.px4`). Quaternions are
tuples (w, x, y, z) in PX4's convention: Hamilton product, and q rotates
vectors from the body frame into the world frame, so R(q) e_z is the body
z-axis seen from the world.
"""

from __future__ import annotations

import math

import numpy as np

from .._jit import jit

#: float32 machine epsilon, PX4's FLT_EPSILON (the threshold of its canonical quaternion).
FLT_EPSILON = 1.1920929e-07
#: i_factor's rate error scale, 400 °/s in rad/s (rate_control.cpp).
I_FACTOR_RATE = math.radians(400.0)


@jit(inline="always")
def quat_multiply(a, b):
    """Hamilton product a ⊗ b of two quaternions (w, x, y, z)."""
    return (
        a[0] * b[0] - a[1] * b[1] - a[2] * b[2] - a[3] * b[3],
        a[0] * b[1] + a[1] * b[0] + a[2] * b[3] - a[3] * b[2],
        a[0] * b[2] - a[1] * b[3] + a[2] * b[0] + a[3] * b[1],
        a[0] * b[3] + a[1] * b[2] - a[2] * b[1] + a[3] * b[0],
    )


@jit(inline="always")
def quat_conjugate(q):
    """q* = (w, −x, −y, −z), the inverse of a unit quaternion."""
    return (q[0], -q[1], -q[2], -q[3])


@jit(inline="always")
def quat_normalize(q):
    """q / ‖q‖."""
    n = np.sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3])
    return (q[0] / n, q[1] / n, q[2] / n, q[3] / n)


@jit(inline="always")
def quat_canonical(q):
    """±q with its first entry of magnitude above FLT_EPSILON positive (matrix::Quaternion
    ::canonical: one of the two quaternions of a rotation, w ≥ 0 in general)."""
    for i in range(4):
        if abs(q[i]) > FLT_EPSILON:
            s = 1.0 if q[i] > 0.0 else -1.0
            return (s * q[0], s * q[1], s * q[2], s * q[3])
    return q


@jit(inline="always")
def body_z_in_world(q):
    """R(q) e_z, the body z-axis in world coordinates (matrix::Quaternion::dcm_z)."""
    w, x, y, z = q
    return (2.0 * (w * y + x * z), 2.0 * (y * z - w * x), w * w - x * x - y * y + z * z)


@jit(inline="always")
def quat_between(src, dst):
    """The shortest rotation taking the unit vector ``src`` to ``dst`` (matrix::Quaternion's
    constructor from two vectors, with its choice of axis for opposite vectors)."""
    cx = src[1] * dst[2] - src[2] * dst[1]
    cy = src[2] * dst[0] - src[0] * dst[2]
    cz = src[0] * dst[1] - src[1] * dst[0]
    dot = src[0] * dst[0] + src[1] * dst[1] + src[2] * dst[2]
    if np.sqrt(cx * cx + cy * cy + cz * cz) < 1e-5 and dot < 0.0:
        ax, ay, az = abs(src[0]), abs(src[1]), abs(src[2])
        if ax < ay:
            e = (1.0, 0.0, 0.0) if ax < az else (0.0, 0.0, 1.0)
        else:
            e = (0.0, 1.0, 0.0) if ay < az else (0.0, 0.0, 1.0)
        w = 0.0
        cx = src[1] * e[2] - src[2] * e[1]
        cy = src[2] * e[0] - src[0] * e[2]
        cz = src[0] * e[1] - src[1] * e[0]
    else:
        src2 = src[0] * src[0] + src[1] * src[1] + src[2] * src[2]
        dst2 = dst[0] * dst[0] + dst[1] * dst[1] + dst[2] * dst[2]
        w = dot + np.sqrt(src2 * dst2)
    return quat_normalize((w, cx, cy, cz))


@jit(inline="always")
def attitude_error(q, qd, yaw_weight):
    """PX4's attitude error e_q (rad-like, 3-tuple): tilt first, then a fraction of the yaw.

    From ``AttitudeControl::update`` (src/modules/mc_att_control/AttitudeControl/
    AttitudeControl.cpp): the reduced set-point q_red = q_tilt ⊗ q, with q_tilt
    the shortest rotation of the body z-axis onto the desired one (or qd itself
    when the tilt is within 1e-5 of 180°); the yaw left over, q_yaw =
    canonical(q_red* ⊗ qd) = (cos(α/2), 0, 0, sin(α/2)), scaled to
    (cos(w·acos q_yaw,w), 0, 0, sin(w·asin q_yaw,z)) with w = MC_YAW_WEIGHT;
    then e_q = 2 · imag(canonical(q* ⊗ q_red ⊗ q_yaw,scaled)), which is
    2 sin(angle/2) times the body-frame error axis.
    """
    tilt = quat_between(body_z_in_world(q), body_z_in_world(qd))
    if abs(tilt[1]) > 1.0 - 1e-5 or abs(tilt[2]) > 1.0 - 1e-5:
        reduced = qd
    else:
        reduced = quat_multiply(tilt, q)
    yaw = quat_canonical(quat_multiply(quat_conjugate(reduced), qd))
    yaw_w = min(max(yaw[0], -1.0), 1.0)
    yaw_z = min(max(yaw[3], -1.0), 1.0)
    scaled = (
        np.cos(yaw_weight * np.arccos(yaw_w)),
        0.0,
        0.0,
        np.sin(yaw_weight * np.arcsin(yaw_z)),
    )
    error = quat_canonical(quat_multiply(quat_conjugate(q), quat_multiply(reduced, scaled)))
    return (2.0 * error[1], 2.0 * error[2], 2.0 * error[3])


@jit(inline="always")
def butterworth2_coefficients(sample_freq, cutoff_freq):
    """(b0, b1, b2, a1, a2) of PX4's 2nd-order Butterworth low-pass (math::LowPassFilter2p).

    Bilinear transform with pre-warping, Ω = tan(π f_c/f_s): b0 = Ω²/c,
    b1 = 2 b0, b2 = b0, a1 = 2(Ω² − 1)/c, a2 = (1 − √2 Ω + Ω²)/c,
    c = 1 + √2 Ω + Ω² (src/lib/mathlib/math/filter/LowPassFilter2p.hpp). A
    cutoff ≤ 0 or ≥ f_s/2 disables the filter (b0 = 1, the rest 0). Hz.
    """
    if sample_freq <= 0.0 or cutoff_freq <= 0.0 or cutoff_freq >= 0.5 * sample_freq:
        return (1.0, 0.0, 0.0, 0.0, 0.0)
    cutoff = max(cutoff_freq, 0.001 * sample_freq)
    ohm = np.tan(np.pi * cutoff / sample_freq)
    k = 2.0 * np.cos(0.25 * np.pi) * ohm
    c = 1.0 + k + ohm * ohm
    b0 = ohm * ohm / c
    return (b0, 2.0 * b0, b0, 2.0 * (ohm * ohm - 1.0) / c, (1.0 - k + ohm * ohm) / c)


@jit(inline="always")
def butterworth2_apply(coefficients, sample, delay1, delay2):
    """One step of the filter in direct form II: (output, new delay1, new delay2)
    (``LowPassFilter2p::apply``)."""
    b0, b1, b2, a1, a2 = coefficients
    delay0 = sample - delay1 * a1 - delay2 * a2
    return delay0 * b0 + delay1 * b1 + delay2 * b2, delay0, delay1


@jit(inline="always")
def butterworth2_steady_delay(coefficients, sample):
    """The delay value at which the filter rests at ``sample``: sample/(1 + a1 + a2)
    (``LowPassFilter2p::reset``, src/lib/mathlib/math/filter/LowPassFilter2p.hpp)."""
    a1, a2 = coefficients[3], coefficients[4]
    return sample / (1.0 + a1 + a2)


@jit(inline="always")
def alpha_coefficient(dt, cutoff_freq):
    """α = Δt/(Δt + 1/(2π f_c)) of PX4's first-order AlphaFilter; 1 (pass-through) for f_c ≤ 0.

    ``AlphaFilter::setParameters(Δt, τ)`` with τ = 1/(2π f_c)
    (src/lib/mathlib/math/filter/AlphaFilter.hpp, main and v1.15 alike). Δt in s, f_c in Hz.
    """
    if cutoff_freq <= 0.0:
        return 1.0
    return dt / (dt + 1.0 / (2.0 * np.pi * cutoff_freq))


@jit(inline="always")
def alpha_filter(state, sample, dt, cutoff_freq):
    """PX4's first-order AlphaFilter: y ← y + α (u − y), α = Δt/(Δt + 1/(2π f_c)).

    Used on the yaw torque with f_c = MC_YAW_TQ_CUTOFF (Hz; ≤ 0 passes the
    sample through). Δt in s (``AlphaFilter::update(x, dt)``,
    src/lib/mathlib/math/filter/AlphaFilter.hpp).
    """
    return state + alpha_coefficient(dt, cutoff_freq) * (sample - state)


@jit(inline="always")
def angular_acceleration(rate, previous_rate, state, dt, cutoff_freq):
    """PX4's D-term signal: the backward difference of the (gyro-filtered) rate through a
    first-order AlphaFilter at f_c = IMU_DGYRO_CUTOFF (Hz), rad/s².

    ``VehicleAngularVelocity::FilterAngularAcceleration``
    (src/modules/sensors/vehicle_angular_velocity/VehicleAngularVelocity.cpp, main and v1.15;
    ``AlphaFilter<float> _lp_filter_acceleration[3]`` in VehicleAngularVelocity.hpp:172,
    first-order since 2021 although IMU_DGYRO_CUTOFF's help text still says 2nd-order
    Butterworth): y ← y + α ((ω − ω_prev)/Δt − y), α = Δt/(Δt + 1/(2π f_c)), with
    α = 1 when f_c ≤ 0 or f_c ≥ f_s/2 (``setCutoffFreq`` refuses those and the filter is
    disabled). Δt = 1/f_s in s.
    """
    alpha = alpha_coefficient(dt, cutoff_freq)
    if cutoff_freq >= 0.5 / dt:
        alpha = 1.0
    return state + alpha * ((rate - previous_rate) / dt - state)


@jit(inline="always")
def i_factor(rate_error):
    """max(0, 1 − (e/400°/s)²): less integral gain at large rate errors (rate_control.cpp)."""
    ratio = rate_error / I_FACTOR_RATE
    return max(0.0, 1.0 - ratio * ratio)


@jit(inline="always")
def integrator_step(integral, rate_error, gain_i, limit, dt, saturation):
    """``RateControl::updateIntegral`` for one axis (src/lib/rate_control/rate_control.cpp).

    ``saturation`` is +1 when the allocator saturated this axis positively, −1
    negatively, 0 otherwise: the error is then kept from pushing further into
    the saturation. Returns clip(I + i_factor(e) K_i e Δt, ±limit).
    """
    if saturation > 0.0:
        rate_error = min(rate_error, 0.0)
    elif saturation < 0.0:
        rate_error = max(rate_error, 0.0)
    value = integral + i_factor(rate_error) * gain_i * rate_error * dt
    if not np.isfinite(value):
        return integral
    return min(max(value, -limit), limit)


@jit(inline="always")
def quat_from_rotation_vector(v):
    """The quaternion of the rotation vector v (axis × angle, rad): matrix::Quaternion's
    constructor from an AxisAngle, the identity below an angle of 1e-10."""
    angle = np.sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2])
    if angle < 1e-10:
        return (1.0, 0.0, 0.0, 0.0)
    s = np.sin(0.5 * angle) / angle
    return (np.cos(0.5 * angle), v[0] * s, v[1] * s, v[2] * s)


@jit(inline="always")
def quat_rotate(q, v):
    """R(q) v: the vector v rotated by the unit quaternion q (matrix::Quaternion::rotateVector)."""
    w, x, y, z = q
    tx = 2.0 * (y * v[2] - z * v[1])
    ty = 2.0 * (z * v[0] - x * v[2])
    tz = 2.0 * (x * v[1] - y * v[0])
    return (
        v[0] + w * tx + y * tz - z * ty,
        v[1] + w * ty + z * tx - x * tz,
        v[2] + w * tz + x * ty - y * tx,
    )


@jit(inline="always")
def reference_model_step(q_ref, correction, qd, yaw_rate, omega_n, dt):
    """One step of PX4 main's attitude reference model: (q_ref, ω_c, ω_cmd) after Δt.

    ``AttitudeControl::propagateReferenceModel`` (src/modules/mc_att_control/
    AttitudeControl/AttitudeControl.cpp, PX4 main since pull request 27255; v1.15 has no
    reference model). In the tangent space of q_ref, e = 2 imag(canonical(q_ref⁻¹ ⊗ q_d))
    follows the critically damped ë = −ω_n² e − 2 ω_n ė, ė = −ω_c, discretised exactly with
    q_d held over the step: with E = e^(−ω_n Δt), a = (1 + ω_n Δt) E, b = Δt E,
    γ = ω_n² Δt E, δ = (1 − ω_n Δt) E,

        Δφ = (1 − a) e + b ω_c + ω_cmd Δt,   ω_c ← γ e + δ ω_c,

    where ω_cmd = (R(q_ref)ᵀ e_z) ψ̇_sp is the commanded yaw rate in q_ref's frame. With a
    yaw rate commanded (|ψ̇_sp| > FLT_EPSILON) the component of ω_c along that axis is
    removed. Then q_ref ← normalise(q_ref ⊗ q(Δφ)). Quaternions (w, x, y, z); rad, rad/s, s.
    """
    q_ref_inv = quat_conjugate(q_ref)
    yaw_axis = body_z_in_world(q_ref_inv)  # the world z-axis in q_ref's frame
    cmd = (yaw_axis[0] * yaw_rate, yaw_axis[1] * yaw_rate, yaw_axis[2] * yaw_rate)
    q_err = quat_canonical(quat_multiply(q_ref_inv, qd))
    e = (2.0 * q_err[1], 2.0 * q_err[2], 2.0 * q_err[3])
    w_dt = omega_n * dt
    emt = np.exp(-w_dt)
    a = (1.0 + w_dt) * emt
    b = dt * emt
    gamma = omega_n * omega_n * dt * emt
    delta = (1.0 - w_dt) * emt
    phi = (
        (1.0 - a) * e[0] + b * correction[0] + cmd[0] * dt,
        (1.0 - a) * e[1] + b * correction[1] + cmd[1] * dt,
        (1.0 - a) * e[2] + b * correction[2] + cmd[2] * dt,
    )
    c = (
        gamma * e[0] + delta * correction[0],
        gamma * e[1] + delta * correction[1],
        gamma * e[2] + delta * correction[2],
    )
    if abs(yaw_rate) > FLT_EPSILON:
        along = c[0] * yaw_axis[0] + c[1] * yaw_axis[1] + c[2] * yaw_axis[2]
        c = (c[0] - along * yaw_axis[0], c[1] - along * yaw_axis[1], c[2] - along * yaw_axis[2])
    return quat_normalize(quat_multiply(q_ref, quat_from_rotation_vector(phi))), c, cmd
