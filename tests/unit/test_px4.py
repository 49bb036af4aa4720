"""PX4Attitude block by block, against PX4's formulas worked by hand, and in closed loop."""

import dataclasses

import numpy as np
import pytest

from prescribed.control.px4 import (
    M_CORRECTION,
    M_DTERM,
    M_INTEGRAL,
    M_PREV_RATE,
    M_SATURATION,
    MEMORY_SIZE,
    PX4Attitude,
    PX4Version,
)
from prescribed.control.px4_allocation import effectiveness, saturation_flags, torque_per_unit
from prescribed.control.px4_blocks import (
    alpha_filter,
    attitude_error,
    body_z_in_world,
    butterworth2_apply,
    butterworth2_coefficients,
    i_factor,
    integrator_step,
    quat_conjugate,
    quat_multiply,
)
from prescribed.control.registry import UnknownLawError, law_class
from prescribed.errors import ScenarioError
from prescribed.model.actuators import RotorActuator
from prescribed.model.attitude import rotation_matrix
from prescribed.model.plant import Plant
from prescribed.model.quaternion import quaternion_from_euler
from prescribed.model.rotors import GRAVITY, RotorParams
from prescribed.scenario import load_scenario, packaged_scenario
from prescribed.scenario.laws import build_controller
from prescribed.study.compare import controller_for
from prescribed.testing import evaluate

ROTORS = RotorParams()
SPAN = ROTORS.speed_max**2 - ROTORS.speed_min**2
#: N·m per unit of normalised torque, worked by hand for eq. (3): roll/pitch √2 c_v l Δ, yaw 4 c_τ Δ
ROLL_PER_UNIT = np.sqrt(2.0) * ROTORS.lift_coefficient * ROTORS.arm_length * SPAN
YAW_PER_UNIT = 4.0 * ROTORS.drag_coefficient * SPAN
PER_UNIT = np.array([ROLL_PER_UNIT, ROLL_PER_UNIT, YAW_PER_UNIT])


def _rate_p_only(**changes):
    """A law whose normalised torque is the rate error itself: P = 1, no I, D, FF or yaw filter."""
    params = {f"MC_{a}RATE_{g}": 0.0 for a in ("ROLL", "PITCH", "YAW") for g in ("I", "D")}
    params.update({f"MC_{a}RATE_P": 1.0 for a in ("ROLL", "PITCH", "YAW")}, MC_YAW_TQ_CUTOFF=0.0)
    params.update(changes)
    return PX4Attitude(**params)


def _rate_setpoint(law, attitude, ref, t=0.0):
    """ω_sp seen through τ: with P = 1 and ω = 0 the normalised torque is ω_sp."""
    x = np.concatenate([attitude, np.zeros(3)])
    return evaluate(law, t, x, np.asarray(ref, dtype=float)) / PER_UNIT


# -- quaternions -------------------------------------------------------------------------------


def test_euler_to_quaternion_gives_the_zyx_rotation(rng):
    for attitude in rng.uniform(-3, 3, (20, 3)):
        w, x, y, z = quaternion_from_euler(*attitude)
        r = np.array(
            [
                [1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
                [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
                [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)],
            ]
        )
        assert np.allclose(r, rotation_matrix(attitude), atol=1e-14)
        assert np.allclose(body_z_in_world((w, x, y, z)), rotation_matrix(attitude)[:, 2])


def test_quaternion_product_composes_rotations(rng):
    a, b = rng.uniform(-2, 2, (2, 3))
    qa, qb = quaternion_from_euler(*a), quaternion_from_euler(*b)
    w, x, y, z = quat_multiply(qa, qb)
    r = rotation_matrix(a) @ rotation_matrix(b)
    assert np.isclose(w * w - x * x - y * y + z * z, r[2, 2])
    assert np.allclose(quat_multiply(qa, quat_conjugate(qa)), (1, 0, 0, 0), atol=1e-15)


# -- attitude error, tilt priority, yaw weight ------------------------------------------------

IDENTITY = (1.0, 0.0, 0.0, 0.0)


def test_pure_tilt_error_is_two_sin_half_angle_about_x():
    phi = 0.4
    e = attitude_error(IDENTITY, quaternion_from_euler(phi, 0, 0), 0.4)
    assert np.allclose(e, (2 * np.sin(phi / 2), 0, 0), atol=1e-15)


@pytest.mark.parametrize("weight", [0.4, 1.0])
def test_pure_yaw_error_is_scaled_by_the_yaw_weight(weight):
    psi = 0.5
    e = attitude_error(IDENTITY, quaternion_from_euler(0, 0, psi), weight)
    assert np.allclose(e, (0, 0, 2 * np.sin(weight * psi / 2)), atol=1e-15)


def test_yaw_rate_setpoint_divides_the_gain_by_the_weight():
    """ω_sp,z = (MC_YAW_P / w) · 2 sin(w ψ/2), ≈ MC_YAW_P ψ for small ψ, whatever w."""
    psi, weight = 0.3, 0.4
    law = _rate_p_only(MC_YAW_WEIGHT=weight)
    sp = _rate_setpoint(law, np.zeros(3), [0, 0, psi, 0, 0, 0, 0, 0, 0])
    assert np.allclose(sp, (0, 0, 2.8 / weight * 2 * np.sin(weight * psi / 2)), atol=1e-12)
    assert abs(sp[2] - 2.8 * psi) < 0.01 * 2.8 * psi


def test_combined_error_corrects_the_tilt_first_and_a_fraction_of_the_yaw():
    """qd = q_z(ψ) q_x(φ) from level: q_tilt turns about Rz(ψ)e_x by φ, the yaw left is ψ, so
    e = 2 imag(q_tilt ⊗ q_z(wψ)), worked out by hand."""
    phi, psi, w = 0.3, 0.4, 0.4
    c, s = np.cos(phi / 2), np.sin(phi / 2)
    cz, sz = np.cos(w * psi / 2), np.sin(w * psi / 2)
    expected = 2 * np.array(
        [
            s * (cz * np.cos(psi) + sz * np.sin(psi)),
            s * (cz * np.sin(psi) - sz * np.cos(psi)),
            c * sz,
        ]
    )
    e = attitude_error(IDENTITY, quaternion_from_euler(phi, 0, psi), w)
    assert np.allclose(e, expected, atol=1e-14)


def test_full_yaw_weight_gives_the_plain_quaternion_error(rng):
    for a, b in rng.uniform(-1, 1, (10, 2, 3)):
        q, qd = quaternion_from_euler(*a), quaternion_from_euler(*b)
        qe = np.array(quat_multiply(quat_conjugate(q), qd))
        qe *= np.sign(qe[0])
        assert np.allclose(attitude_error(q, qd, 1.0), 2 * qe[1:], atol=1e-12)


# -- rate set-point: limits and yaw feed-forward -----------------------------------------------


def _world_z_in_body(attitude):
    phi, theta = attitude[:2]
    return np.array([-np.sin(theta), np.sin(phi) * np.cos(theta), np.cos(phi) * np.cos(theta)])


def test_only_the_yaw_rate_is_fed_forward_about_the_world_z_axis():
    """1.15: R(q)ᵀ e_z ψ̇d is added to the P law's rate set-point; φ̇d and θ̇d are not."""
    attitude = np.array([0.3, -0.2, 0.7])
    law = _rate_p_only(px4_version="1.15")
    yaw_rate = 0.8
    sp = _rate_setpoint(law, attitude, [*attitude, 0.5, -0.6, yaw_rate, 0, 0, 0])
    assert np.allclose(sp, _world_z_in_body(attitude) * yaw_rate, atol=1e-12)


def test_main_feeds_the_yaw_rate_forward_through_the_reference_model():
    """main: the first set-point snaps the model (ω_cmd = 0, nothing fed forward); from the
    next, ω_cmd = R(q_ref)ᵀ e_z ψ̇d, rotated into the body frame, is fed forward at unity gain,
    and q_ref turns by ω_cmd Δt, which the P law sees as a yaw error of that size."""
    attitude, yaw_rate, dt = np.array([0.3, -0.2, 0.7]), 0.8, 1e-3
    law = _rate_p_only()
    x, ref = (
        np.concatenate([attitude, np.zeros(3)]),
        np.array([*attitude, 0.5, -0.6, yaw_rate, 0, 0, 0]),
    )
    memory = np.zeros(MEMORY_SIZE)
    first = evaluate(law, 0.0, x, ref, memory) / PER_UNIT
    assert np.allclose(first, 0.0, atol=1e-15)
    second = evaluate(law, dt, x, ref, memory) / PER_UNIT
    ahead = yaw_rate * dt * (law.MC_YAW_P / law.MC_YAW_WEIGHT)  # the P law on q_ref's lead
    assert np.allclose(second, _world_z_in_body(attitude) * yaw_rate, atol=1.01 * ahead)
    assert not np.allclose(second, _world_z_in_body(attitude) * yaw_rate, atol=1e-6)


def test_rate_setpoint_is_limited_by_the_rate_maxima():
    """One axis at a time: 4 · 2 sin(0.75) = 5.5 rad/s and 7 · 2 sin(0.5) = 6.7 rad/s asked for."""
    law = _rate_p_only()
    limits = np.radians([220.0, 220.0, 200.0])
    for axis, angle in ((0, 1.5), (1, -1.5), (2, 2.5)):
        ref = np.zeros(9)
        ref[axis] = angle
        sp = _rate_setpoint(law, np.zeros(3), ref)
        assert np.isclose(sp[axis], np.sign(angle) * limits[axis], rtol=1e-12)


# -- rate PID ----------------------------------------------------------------------------------


def test_i_factor_by_hand():
    assert i_factor(0.0) == 1.0
    assert np.isclose(i_factor(np.radians(200.0)), 0.75)
    assert i_factor(np.radians(400.0)) == 0.0 and i_factor(-np.radians(600.0)) == 0.0


def test_integrator_grows_by_ki_e_dt_and_stops_at_its_limit():
    law = PX4Attitude(MC_ROLLRATE_P=0.0, MC_ROLLRATE_D=0.0, MC_ROLLRATE_I=5.0, MC_ROLLRATE_K=2.0)
    memory = np.zeros(MEMORY_SIZE)
    dt, err = 1e-3, 0.2  # rad/s, rate set-point 0 and roll rate −0.2
    x, ref = np.array([0, 0, 0, -err, 0, 0.0]), np.zeros(9)
    gain = 2.0 * 5.0 * i_factor(err)
    first = 0.02  # PX4's first Δt: the time since _last_run = 0, clamped to 20 ms
    for k in range(400):
        c = evaluate(law, k * dt, x, ref, memory)[0] / ROLL_PER_UNIT
        integrated = first + dt * (k - 1) if k else 0.0  # the torque uses the integral before
        assert np.isclose(c, min(gain * err * integrated, 0.3), rtol=1e-9, atol=1e-15), k
    assert memory[M_INTEGRAL] == 0.3  # MC_RR_INT_LIM


def test_integrator_freezes_into_a_saturation_and_unwinds_out_of_it():
    assert integrator_step(0.1, 0.5, 1.0, 0.3, 1e-3, 1.0) == 0.1
    assert integrator_step(0.1, -0.5, 1.0, 0.3, 1e-3, 1.0) < 0.1
    assert integrator_step(-0.1, -0.5, 1.0, 0.3, 1e-3, -1.0) == -0.1
    assert integrator_step(0.1, 0.5, 1.0, 0.3, 1e-3, 0.0) > 0.1


@pytest.mark.parametrize("rate_p, saturated", [(2.0, True), (0.3, False)])
def test_saturated_roll_freezes_the_roll_integral(rate_p, saturated):
    """A roll rate error of 1 rad/s: with P = 2 the torque asked for (c = 2) clips the motors,
    the allocator flags roll, and the integral stops after the first call (whose 20 ms step
    comes before any flag); with P = 0.3 it integrates."""
    law = PX4Attitude(MC_ROLLRATE_P=rate_p)
    memory = np.zeros(MEMORY_SIZE)
    x = np.array([0, 0, 0, -1.0, 0, 0])
    for k in range(50):
        evaluate(law, k * 1e-3, x, np.zeros(9), memory)
    assert memory[M_SATURATION] == (1.0 if saturated else 0.0) and memory[M_SATURATION + 1] == 0
    expected = 0.2 * i_factor(1.0) * (0.02 + (0.0 if saturated else 49 * 1e-3))
    assert np.isclose(memory[M_INTEGRAL], expected, rtol=1e-12, atol=0.0)


def test_d_term_is_minus_kd_times_the_filtered_rate_slope():
    law = PX4Attitude(MC_ROLLRATE_P=0.0, MC_ROLLRATE_I=0.0, MC_ROLLRATE_FF=0.0)
    memory, slope, dt = np.zeros(MEMORY_SIZE), 2.0, 1e-3  # roll rate ramps at 2 rad/s²
    for k in range(1000):
        c = evaluate(law, k * dt, np.array([0, 0, 0, slope * k * dt, 0, 0]), np.zeros(9), memory)
    assert np.isclose(c[0] / ROLL_PER_UNIT, -0.003 * slope, rtol=1e-6)


# -- filters -----------------------------------------------------------------------------------


def _response(coefficients, f, fs):
    b0, b1, b2, a1, a2 = coefficients
    z = np.exp(-2j * np.pi * f / fs)
    return (b0 + b1 * z + b2 * z * z) / (1 + a1 * z + a2 * z * z)


def test_butterworth_has_unit_dc_gain_and_minus_3_db_at_its_cutoff():
    fs, fc = 1000.0, 20.0
    coefficients = butterworth2_coefficients(fs, fc)
    assert np.isclose(abs(_response(coefficients, 0.0, fs)), 1.0, rtol=1e-12)
    assert np.isclose(abs(_response(coefficients, fc, fs)), 1 / np.sqrt(2), rtol=1e-9)
    assert abs(_response(coefficients, 10 * fc, fs)) < 0.011  # 2nd order: −40 dB a decade
    y, d1, d2 = 0.0, 0.0, 0.0
    for _ in range(2000):
        y, d1, d2 = butterworth2_apply(coefficients, 1.0, d1, d2)
    assert np.isclose(y, 1.0, rtol=1e-12)
    assert butterworth2_coefficients(fs, 0.0) == (1.0, 0.0, 0.0, 0.0, 0.0)  # 0 disables


def test_yaw_torque_low_pass_step_response():
    """y_n = 1 − (1 − α)^n with α = Δt/(Δt + 1/(2π f_c)): 63 % after one time constant."""
    dt, fc = 1e-3, 2.0
    alpha = dt / (dt + 1 / (2 * np.pi * fc))
    y = 0.0
    for n in range(1, 200):
        y = alpha_filter(y, 1.0, dt, fc)
        assert np.isclose(y, 1 - (1 - alpha) ** n, rtol=1e-12)
    assert alpha_filter(0.3, 1.0, dt, 0.0) == 1.0
    law = PX4Attitude(MC_YAWRATE_I=0.0)
    memory, x = np.zeros(MEMORY_SIZE), np.array([0, 0, 0, 0, 0, -0.1])
    taus = [evaluate(law, k * dt, x, np.zeros(9), memory)[2] for k in range(100)]
    steps = round(1 / (2 * np.pi * fc) / dt)  # one time constant, 80 steps
    first = 0.02 / (0.02 + 1 / (2 * np.pi * fc))  # the first call's 20 ms step
    assert np.isclose(taus[0] / (0.2 * 0.1 * YAW_PER_UNIT), first)
    assert np.isclose(
        taus[steps] / (0.2 * 0.1 * YAW_PER_UNIT), 1 - (1 - first) * (1 - alpha) ** steps
    )


# -- allocation --------------------------------------------------------------------------------


def test_normalisation_follows_pxs_pseudo_inverse_scaling():
    """PX4's recipe on pinv(B) for the rotors' mixer: 5.93 and 2.57 N·m per unit."""
    b = ROTORS.mixer_matrix() * SPAN
    assert np.allclose(np.array(effectiveness(0.25, 2.98e-5, 1.14e-6, SPAN)), b)
    mix = np.linalg.pinv(b)  # columns thrust, roll, pitch, yaw
    scale_rp = max(
        np.linalg.norm(mix[:, k]) / np.sqrt(np.sum(np.abs(mix[:, k]) > 1e-3) / 2) for k in (1, 2)
    )
    scale_yaw = mix[:, 3].max()
    assert np.allclose(np.abs(mix[:, 1] / scale_rp)[[1, 3]], 1 / np.sqrt(2))
    assert np.allclose(np.abs(mix[:, 3] / scale_yaw), 1.0)
    per_unit = torque_per_unit(tuple(map(tuple, b)))
    assert np.allclose(per_unit, [1 / scale_rp, 1 / scale_rp, 1 / scale_yaw], rtol=1e-12)
    assert np.allclose(per_unit, PER_UNIT, rtol=1e-12)
    assert round(per_unit[0], 2) == 5.93 and round(per_unit[2], 2) == 2.57


def test_saturation_flags_from_the_clipped_allocation():
    b = effectiveness(0.25, 2.98e-5, 1.14e-6, SPAN)
    hover_u = ROTORS.mass * GRAVITY / (4 * ROTORS.lift_coefficient * SPAN)  # 0.29 a motor
    hover = (hover_u,) * 4
    assert saturation_flags(b, hover, 0.2, -0.2, 0.1) == (0.0, 0.0, 0.0)
    # roll takes ∓1/√2 per unit on motors 2 and 4: motor 2 reaches 0 at c = 0.29·√2 = 0.41
    assert saturation_flags(b, hover, 0.99 * hover_u * np.sqrt(2), 0.0, 0.0) == (0.0, 0.0, 0.0)
    # clipping motor 2 (yaw −c_τ) up to 0 also gives negative yaw: yaw is short too, positively
    assert saturation_flags(b, hover, 1.01 * hover_u * np.sqrt(2), 0.0, 0.0) == (1.0, 0.0, 1.0)
    # pitch −1.2: motor 1 clipped up by 0.56, motor 3 down by 0.14, both yaw +c_τ: yaw too high
    assert saturation_flags(b, hover, 0.0, -1.2, 0.0) == (0.0, -1.0, -1.0)
    assert saturation_flags(b, hover, 0.0, 0.0, 0.5)[2] == 1.0  # yaw: motors 2, 4 go below 0


# -- parameters, versions, names ---------------------------------------------------------------


def test_version_selects_the_attitude_gain_defaults():
    assert PX4Attitude().MC_ROLL_P == 4.0 and PX4Attitude().MC_PITCH_P == 4.0
    old = PX4Attitude(px4_version="1.15")
    assert old.px4_version is PX4Version.V1_15 and old.MC_ROLL_P == old.MC_PITCH_P == 6.5
    assert PX4Attitude(px4_version="1.15", MC_ROLL_P=5.0).MC_ROLL_P == 5.0
    with pytest.raises(ValueError, match="MC_YAW_WEIGHT"):
        PX4Attitude(MC_YAW_WEIGHT=1.5)


def test_toml_table_takes_px4_names_and_version():
    law = build_controller({"kind": "px4", "px4_version": "1.15", "MC_YAW_P": 3.0}, Plant())
    assert law.MC_ROLL_P == 6.5 and law.MC_YAW_P == 3.0
    with pytest.raises(ScenarioError, match="px4_version"):
        build_controller({"kind": "px4", "px4_version": "1.14"}, Plant())


def test_rotor_fields_default_from_the_vehicle():
    actuator = RotorActuator(rotors=RotorParams(arm_length=0.3, mass=2.5))
    law = build_controller({"kind": "px4"}, Plant(), actuator=actuator)
    assert law.rotor_arm_length == 0.3 and law.vehicle_mass == 2.5


def test_old_kind_name_says_it_was_renamed():
    with pytest.raises(UnknownLawError, match="renamed 'cascade-pid'"):
        law_class("px4-cascade")
    with pytest.raises(ScenarioError, match="renamed"):
        build_controller({"kind": "px4-cascade"}, Plant())


# -- closed loop -------------------------------------------------------------------------------


def test_tracks_the_paper_reference_with_rotors_in_the_loop():
    """Without roll/pitch rate feed-forward a P attitude loop lags a sinusoid of amplitude A and
    frequency ω by about A ω / MC_ROLL_P (0.3 · 1 / 4 = 0.075 rad); the torque stays within the
    rotors' authority and the motors never saturate."""
    sc = load_scenario(packaged_scenario("paper-ts6-accel-rotors"))
    law = controller_for("px4", sc)
    res = dataclasses.replace(sc, controller=law).simulate()
    m = res.metrics_of(0)
    assert m["status"] == "ok" and m["saturation_time"] == 0.0
    late = np.abs(res.error[0, res.error.shape[1] * 11 // 30 :, :2]).max()
    assert 0.075 * 0.8 < late < 0.075 * 1.25, late
    assert m["peak_torque"] < ROLL_PER_UNIT
    faster = dataclasses.replace(
        sc, controller=dataclasses.replace(law, MC_ROLL_P=6.5, MC_PITCH_P=6.5)
    ).simulate()
    assert np.abs(faster.error[0, faster.error.shape[1] * 11 // 30 :, :2]).max() < late


# -- PX4's first step, D-term filter, gyro filter and reference model, worked from its source ----


def _alpha(dt, fc):
    return dt / (dt + 1 / (2 * np.pi * fc))


@pytest.mark.parametrize(("version", "cutoff"), [("main", 20.0), ("1.15", 30.0)])
def test_d_term_is_a_first_order_alpha_filter_on_the_rate_slope(version, cutoff):
    """VehicleAngularVelocity: ω̇_f ← ω̇_f + α((ω − ω_prev)/Δt − ω̇_f), starting at rest.
    At rest, then a roll rate of 0.1 rad/s 1 ms later: ω̇_f = α · 100 rad/s² (11.16 on main),
    and c = P(−0.1) − D ω̇_f (no integral yet: the first call's rate error was 0)."""
    law = PX4Attitude(px4_version=version, IMU_GYRO_CUTOFF=0.0)
    assert law.IMU_DGYRO_CUTOFF == cutoff
    memory = np.zeros(MEMORY_SIZE)
    evaluate(law, 0.0, np.zeros(6), np.zeros(9), memory)
    tau = evaluate(law, 1e-3, np.array([0, 0, 0, 0.1, 0, 0]), np.zeros(9), memory)
    accel = _alpha(1e-3, cutoff) * 0.1 / 1e-3
    assert version != "main" or round(accel, 2) == 11.16
    assert np.isclose(tau[0], ROLL_PER_UNIT * (0.15 * -0.1 - 0.003 * accel), rtol=1e-12)


def test_gyro_low_pass_filters_the_rate_the_loop_and_the_d_term_see():
    """LowPassFilter2p at IMU_GYRO_CUTOFF on ω, from rest: the first filtered sample of a step
    is b0 · ω (direct form II with zero delays), and the D-term differentiates that."""
    law = PX4Attitude(MC_ROLLRATE_I=0.0)
    memory = np.zeros(MEMORY_SIZE)
    evaluate(law, 0.0, np.zeros(6), np.zeros(9), memory)
    tau = evaluate(law, 1e-3, np.array([0, 0, 0, 0.1, 0, 0]), np.zeros(9), memory)
    rate = butterworth2_coefficients(1000.0, 40.0)[0] * 0.1
    accel = _alpha(1e-3, 20.0) * rate / 1e-3
    assert np.isclose(tau[0], ROLL_PER_UNIT * (0.15 * -rate - 0.003 * accel), rtol=1e-12)
    memory = np.zeros(MEMORY_SIZE)  # a steady rate passes unchanged, with no slope
    x = np.array([0, 0, 0, 0.3, 0, 0])
    for k in range(5):
        evaluate(law, k * 1e-3, x, np.zeros(9), memory)
    assert np.isclose(memory[M_PREV_RATE], 0.3, rtol=1e-12) and abs(memory[M_DTERM]) < 1e-9


def test_first_call_takes_the_20_ms_clamp_of_the_rate_loop():
    """MulticopterRateControl::Run: Δt = clip(now − _last_run, 0.125 ms, 20 ms), _last_run = 0,
    so the first Δt is 20 ms. x = (0, 0, 0, 0, 0, −1), ref = 0: the yaw torque is the yaw
    low-pass's first step on P·1 = 0.2, and the integral advances by K_i i_factor(1) 1 · 0.02."""
    law = PX4Attitude()
    memory = np.zeros(MEMORY_SIZE)
    x = np.array([0, 0, 0, 0, 0, -1.0])
    tau = evaluate(law, 0.0, x, np.zeros(9), memory)
    assert np.isclose(tau[2], YAW_PER_UNIT * _alpha(0.02, 2.0) * 0.2, rtol=1e-12)
    assert round(tau[2], 4) == 0.1030
    assert np.isclose(memory[M_INTEGRAL + 2], 0.1 * i_factor(1.0) * 0.02, rtol=1e-12)
    evaluate(law, 1e-3, x, np.zeros(9), memory)
    assert np.isclose(memory[M_INTEGRAL + 2], 0.1 * i_factor(1.0) * 0.021, rtol=1e-12)
    memory = np.zeros(MEMORY_SIZE)  # a long gap is clamped to 20 ms as well
    evaluate(law, 0.0, x, np.zeros(9), memory)
    evaluate(law, 5.0, x, np.zeros(9), memory)
    assert np.isclose(memory[M_INTEGRAL + 2], 0.1 * i_factor(1.0) * 0.04, rtol=1e-12)


def test_main_tracks_the_reference_model_not_the_set_point():
    """A 0.1 rad roll step 1 ms after a level start. On main q_ref follows q_d through the
    critically damped model at ω_n = 50 rad/s; about the x-axis alone it is the scalar
    recursion e = 2 sin((0.1 − φ_ref)/2), φ_ref += (1 − a) e + b ω_c, ω_c = γ e + δ ω_c,
    and the rate set-point is MC_ROLL_P · 2 sin(φ_ref/2), the P law on q_ref from level
    (4.8e-4 rad/s at 1 ms, 0.285 at 50 ms). On 1.15 the step is seen at once: 6.5 · 2 sin(0.05).
    """
    ref = np.zeros(9)
    ref[0] = 0.1
    dt, wn = 1e-3, 50.0
    emt = np.exp(-wn * dt)
    a, b, g, d = (1 + wn * dt) * emt, dt * emt, wn * wn * dt * emt, (1 - wn * dt) * emt
    law = _rate_p_only()
    memory = np.zeros(MEMORY_SIZE)
    evaluate(law, 0.0, np.zeros(6), np.zeros(9), memory)
    phi, correction = 0.0, 0.0
    for k in range(1, 51):
        e = 2 * np.sin((0.1 - phi) / 2)
        phi, correction = phi + (1 - a) * e + b * correction, g * e + d * correction
        sp = evaluate(law, k * dt, np.zeros(6), ref, memory)[0] / ROLL_PER_UNIT
        assert np.isclose(sp, 4.0 * 2 * np.sin(phi / 2), rtol=1e-9), k
        if k == 1:
            assert round(sp, 5) == 0.00048
    assert round(sp, 3) == 0.285
    old = _rate_p_only(px4_version="1.15")
    memory = np.zeros(MEMORY_SIZE)
    evaluate(old, 0.0, np.zeros(6), np.zeros(9), memory)
    sp = evaluate(old, dt, np.zeros(6), ref, memory)[0] / ROLL_PER_UNIT
    assert np.isclose(sp, 6.5 * 2 * np.sin(0.05), rtol=1e-12)


def test_reference_model_feed_forward_is_scaled_and_clipped():
    """MC_REF_FF scales the model's ω_c fed forward and MC_REF_FF_MAX clips it per axis: with
    the model's state known after one step, the set-point differs from MC_REF_FF = 0 by
    MC_REF_FF · ω_c rotated into the body (here the identity: q = q_ref's start)."""
    ref = np.zeros(9)
    ref[0] = 0.1
    outs = {}
    for ff, ff_max in ((0.0, 100.0), (1.0, 0.0), (1.0, 0.01)):
        law = _rate_p_only(MC_REF_FF=ff, MC_REF_FF_MAX=ff_max)
        memory = np.zeros(MEMORY_SIZE)
        evaluate(law, 0.0, np.zeros(6), np.zeros(9), memory)
        outs[ff, ff_max] = evaluate(law, 1e-3, np.zeros(6), ref, memory)[0] / ROLL_PER_UNIT
        correction = memory[M_CORRECTION]
    assert correction > 0
    q_rel_x = np.sin(0.5 * (outs[0.0, 100.0] / 4.0))  # q_ref's small lead: ω_c barely rotated
    assert np.isclose(outs[1.0, 0.0] - outs[0.0, 100.0], correction, rtol=1e-3 + q_rel_x)
    assert np.isclose(outs[1.0, 0.01] - outs[0.0, 100.0], np.radians(0.01), rtol=1e-9)
    with pytest.raises(ValueError, match="MC_REF_FF"):
        PX4Attitude(MC_REF_FF=1.5)


def test_version_defaults_of_the_filters_and_the_model():
    main, old = PX4Attitude(), PX4Attitude(px4_version="1.15")
    assert (main.IMU_DGYRO_CUTOFF, main.MC_YAW_TQ_CUTOFF, main.MC_REF_W_N) == (20.0, 2.0, 50.0)
    assert (old.IMU_DGYRO_CUTOFF, old.MC_YAW_TQ_CUTOFF, old.MC_REF_W_N) == (30.0, 0.0, 0.0)
    assert main.IMU_GYRO_CUTOFF == old.IMU_GYRO_CUTOFF == 40.0


def test_the_400_hz_scenario_runs_px4_at_its_default_rate():
    """scenarios/px4-400hz-rotors.toml: PX4 main's defaults called every 2.5 ms with rotors in
    the loop; it tracks the paper's reference with the P-loop lag of about A ω / MC_ROLL_P
    (0.075 rad), more for the filters' and the reference model's delay, and never saturates."""
    sc = load_scenario(packaged_scenario("px4-400hz-rotors"))
    assert sc.method.dt == 0.0025 and isinstance(sc.controller, PX4Attitude)  # the law's period
    res = dataclasses.replace(sc, duration=10.0).simulate()
    m = res.metrics_of(0)
    assert m["status"] == "ok" and m["saturation_time"] == 0.0
    late = np.abs(res.error[0, res.error.shape[1] * 6 // 10 :, :2]).max()
    assert 0.075 < late < 0.075 * 1.5, late
