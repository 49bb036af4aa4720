"""The quaternion plant: conversions, kinematics, invariants, agreement with the Euler plant."""

import dataclasses

import numpy as np
import pytest

import prescribed as ps
from prescribed.control.law import spec_of
from prescribed.model.attitude import rate_matrix, rotation_matrix
from prescribed.model.plant import PlantModel
from prescribed.model.quaternion import (
    euler_to_quaternion,
    quaternion_derivative,
    quaternion_rotation,
    quaternion_to_euler,
    uniform_quaternions,
    wrap_angles,
)
from prescribed.scenario import load_scenario, packaged_scenario

QUATERNION = ps.Plant(model="quaternion")


def _euler_states(rng, n, pitch=1.2):
    return rng.uniform([-np.pi, -pitch, -np.pi], [np.pi, pitch, np.pi], (n, 3))


def test_quaternion_of_euler_angles_rotates_like_the_zyx_matrix(rng):
    for attitude in _euler_states(rng, 50):
        q = euler_to_quaternion(attitude)
        assert abs(np.linalg.norm(q) - 1.0) < 1e-15
        assert np.allclose(quaternion_rotation(q), rotation_matrix(attitude), atol=1e-15)


def test_euler_angles_of_a_quaternion_invert_the_conversion(rng):
    attitude = _euler_states(rng, 200, pitch=np.pi / 2 - 1e-3)
    q = euler_to_quaternion(attitude)
    assert np.allclose(quaternion_to_euler(q), attitude, atol=1e-12)
    assert np.allclose(quaternion_to_euler(-q), attitude, atol=1e-12)  # q and −q: one rotation


def test_extracted_angles_lie_in_the_documented_ranges(rng):
    q = uniform_quaternions(rng, 2000)
    angles = quaternion_to_euler(q)
    assert np.all(np.abs(angles[:, [0, 2]]) <= np.pi) and np.all(np.abs(angles[:, 1]) <= np.pi / 2)
    assert np.allclose(
        quaternion_rotation(euler_to_quaternion(angles)), quaternion_rotation(q), atol=1e-9
    )


def test_uniform_quaternions_are_uniform_on_so3(rng):
    """Under the Haar measure, the rotation angle α has density (1 − cos α)/π on [0, π]."""
    q = uniform_quaternions(rng, 200_000)
    angle = 2 * np.arccos(np.clip(q[:, 0], -1, 1))
    assert np.all(q[:, 0] >= 0)
    assert abs(np.mean(angle) - (np.pi / 2 + 2 / np.pi)) < 5e-3  # E[α] = π/2 + 2/π
    assert abs(np.mean(np.cos(angle)) + 0.5) < 5e-3  # E[cos α] = −1/2


def test_quaternion_kinematics_match_the_euler_kinematics_by_finite_differences(rng):
    """d/dt q(Θ(t)) along Θ̇ = S(Θ) ω equals ½ q ⊗ (0, ω) of eq. (2)'s ω."""
    h = 1e-6
    for _ in range(20):
        attitude = _euler_states(rng, 1)[0]
        rate = rng.uniform(-2, 2, 3)
        attitude_dot = rate_matrix(attitude) @ rate
        fd = (
            euler_to_quaternion(attitude + h * attitude_dot)
            - euler_to_quaternion(attitude - h * attitude_dot)
        ) / (2 * h)
        q = euler_to_quaternion(attitude)
        assert np.allclose(quaternion_derivative(*q, *rate), fd, atol=1e-8)


def test_wrap_angles_maps_into_half_open_interval():
    a = np.array([np.pi, -np.pi, 3 * np.pi, 0.5, -7.0])
    assert np.allclose(wrap_angles(a), [np.pi, np.pi, np.pi, 0.5, -7.0 + 2 * np.pi])


def test_the_plant_model_is_validated():
    assert ps.Plant(model="quaternion").model is PlantModel.QUATERNION
    assert ps.Plant().model is PlantModel.EULER and ps.Plant().state_size == 6
    with pytest.raises(ValueError, match='model must be "euler" or "quaternion"'):
        ps.Plant(model="matrix")


@pytest.fixture(scope="module")
def paper():
    return load_scenario(packaged_scenario("paper-ts6-accel"))


def _on(scenario, plant_model, **changes):
    plant = dataclasses.replace(scenario.plant, model=plant_model)
    return dataclasses.replace(scenario, plant=plant, **changes)


def test_the_two_plants_agree_away_from_the_singularity(paper):
    euler = paper.simulate()
    quat = _on(paper, "quaternion").simulate()
    assert euler.statuses() == quat.statuses() == [ps.Status.OK]
    assert np.abs(euler.state - quat.state).max() < 1e-9
    assert np.abs(euler.quaternion - quat.quaternion).max() < 1e-9
    assert np.allclose(euler.metrics, quat.metrics, rtol=1e-6, atol=1e-12, equal_nan=True)
    assert quat.quaternion_plant and not euler.quaternion_plant


def test_the_plants_agree_on_the_adaptive_path(paper):
    adaptive = ps.Adaptive(rtol=1e-10, atol=1e-12)
    short = dict(duration=4.0, controller=ps.Backstepping())
    euler = _on(paper, "euler", **short).simulate(method=adaptive)
    quat = _on(paper, "quaternion", **short).simulate(method=adaptive)
    assert euler.statuses() == quat.statuses() == [ps.Status.OK]
    assert np.abs(euler.state - quat.state).max() < 1e-8


def test_a_quaternion_initial_state_equals_its_euler_angles(paper, rng):
    attitude = _euler_states(rng, 4, pitch=1.0)
    rates = rng.uniform(-1, 1, (4, 3))
    as_euler = np.column_stack([attitude, rates])
    as_quaternion = np.column_stack([euler_to_quaternion(attitude), rates])
    for model in ("euler", "quaternion"):
        sc = _on(paper, model, duration=2.0, controller=ps.Backstepping())
        a, b = sc.simulate(initial=as_euler), sc.simulate(initial=as_quaternion)
        assert np.abs(a.state - b.state).max() < 1e-12, model


TORQUE_FREE = dict(
    controller=ps.ZeroTorque(),
    reference=ps.Constant([0.0, 0.0, 0.0]),
    disturbance=ps.NO_DISTURBANCE,
)


def test_torque_free_motion_keeps_energy_momentum_and_unit_norm():
    """Intermediate-axis tumbling for 100 s: ½ωᵀJω and R(q)Jω drift < 1e-9, ‖q‖ − 1 ≈ 0."""
    plant = ps.Plant(inertia=(0.039, 0.055, 0.071), model="quaternion")
    x0 = np.array([0.2, -0.3, 0.1, 0.05, 2.0, 0.05])
    res = ps.simulate(plant=plant, initial=x0, duration=100.0, **TORQUE_FREE)
    assert res.statuses() == [ps.Status.OK]
    rate = res.state[0, :, 3:]
    energy = plant.kinetic_energy(rate)
    momentum = np.einsum(
        "rij,jk,rk->ri", quaternion_rotation(res.quaternion[0]), plant.inertia, rate
    )
    assert np.abs(energy / energy[0] - 1).max() < 1e-9
    assert np.abs(momentum - momentum[0]).max() / np.linalg.norm(momentum[0]) < 1e-9
    assert np.abs(np.linalg.norm(res.quaternion[0], axis=1) - 1).max() < 1e-14
    assert np.abs(res.state[0, :, 1]).max() > 1.4  # it tumbles: pitch goes far


def test_a_flip_through_ninety_degrees_pitch_completes_on_the_quaternion_plant():
    x0 = np.array([0.0, 1.2, 0.0, 0.0, 3.0, 0.0])  # pitching at 3 rad/s through θ = π/2
    euler = ps.simulate(plant=ps.Plant(), initial=x0, duration=2.0, **TORQUE_FREE)
    quat = ps.simulate(plant=QUATERNION, initial=x0, duration=2.0, **TORQUE_FREE)
    assert euler.statuses() == [ps.Status.GIMBAL_LOCK]
    assert quat.statuses() == [ps.Status.OK]
    # a pure pitch rotation by 1.2 + 3 t rad: q = (cos, 0, sin, 0) of half the angle
    half = 0.5 * (1.2 + 3.0 * quat.time)
    expected = np.column_stack([np.cos(half), 0 * half, np.sin(half), 0 * half])
    sign = np.sign(np.sum(quat.quaternion[0] * expected, axis=1))[:, None]
    assert np.abs(quat.quaternion[0] * sign - expected).max() < 1e-12


def test_a_law_singular_at_ninety_degrees_reports_its_own_status(paper):
    x0 = np.array([0.0, 1.5, 0.0, 0.0, 8.0, 0.0])  # faster than the law can stop
    sc = _on(
        paper,
        "quaternion",
        duration=2.0,
        disturbance=ps.NO_DISTURBANCE,
        controller=ps.Backstepping(),
    )
    res = sc.simulate(initial=x0)
    assert res.statuses() == [ps.Status.LAW_SINGULAR]
    last = res.state[0, res.rows[0] - 1]
    assert abs(last[1]) <= sc.plant.gimbal_limit  # it stopped before evaluating the law past it
    assert spec_of(sc.controller).euler_singular
    assert not spec_of(ps.ZeroTorque()).euler_singular


def test_the_tracking_error_is_wrapped_on_the_quaternion_plant():
    x0 = np.array([0.0, 0.0, 3.1, 0.0, 0.0, 0.4])  # yaw turning through ±π
    res = ps.simulate(plant=QUATERNION, initial=x0, duration=1.0, **TORQUE_FREE)
    psi = res.state[0, :, 2]
    assert psi.max() <= np.pi and psi.min() < -3.0  # extracted yaw wrapped past π
    assert np.abs(res.error[0, :, 2]).max() <= np.pi
    assert np.allclose(res.error[0, :, 2], wrap_angles(3.1 + 0.4 * res.time), atol=1e-12)


def test_trajectory_files_gain_the_quaternion_columns(paper, tmp_path):
    res = _on(paper, "quaternion", duration=0.5, controller=ps.Backstepping()).simulate()
    assert res.columns[-4:] == ("q_w", "q_x", "q_y", "q_z")
    res.save(tmp_path)
    back = ps.SimResult.load(tmp_path)
    assert back.quaternion_plant and np.array_equal(back.quaternion, res.quaternion)
    header = (tmp_path / "trajectory.csv").read_text().splitlines()[0]
    assert header.endswith("q_w,q_x,q_y,q_z")
    assert "q_w" not in paper.simulate().columns


def test_the_reference_on_so3_differentiates_consistently(paper):
    """ω_d is the body rate of q_d(t), and ω̇_d its derivative, by finite differences."""
    from prescribed.model.quaternion import reference_on_so3

    h = 1e-6
    for t in (0.3, 1.7, 4.0):
        refs = {s: np.concatenate(paper.reference(t + s)) for s in (-h, 0.0, h)}
        q, w, w_dot = (np.array(v) for v in reference_on_so3(refs[0.0]))
        q_dot = np.array(reference_on_so3(refs[h])[0]) - np.array(reference_on_so3(refs[-h])[0])
        assert np.allclose(q_dot / (2 * h), quaternion_derivative(*q, *w), atol=1e-8)
        fd = np.array(reference_on_so3(refs[h])[1]) - np.array(reference_on_so3(refs[-h])[1])
        assert np.allclose(fd / (2 * h), w_dot, atol=1e-7)


def test_the_plants_agree_with_rotors_noise_and_delay(paper):
    """Sensors and actuators see (Θ, ω) alike on both plants: the same seeded noise draws,
    the same delayed samples, the same rotor allocation."""
    from prescribed.model.actuators import RotorActuator
    from prescribed.model.sensors import Sensors

    extra = dict(
        actuator=RotorActuator(),
        sensors=Sensors(delay=2, attitude_noise=1e-4, rate_noise=1e-3, seed=5),
        duration=8.0,
    )
    euler = _on(paper, "euler", **extra).simulate()
    quat = _on(paper, "quaternion", **extra).simulate()
    assert euler.statuses() == quat.statuses() == [ps.Status.OK]
    assert np.abs(euler.state - quat.state).max() < 1e-9
    assert np.abs(euler.motor_speed - quat.motor_speed).max() < 1e-6
