"""The vehicle: layouts, allocation from geometry, the 6-DOF right-hand side, refusals."""

import numpy as np
import pytest

from prescribed.model.rigid_body import ETA, Q, V, W, multirotor_derivative
from prescribed.model.rotors import GRAVITY
from prescribed.model.vehicle import PRESETS, Vehicle, allocate_thrusts, frame_positions


@pytest.mark.parametrize("preset", sorted(PRESETS))
def test_hover_speeds_give_the_weight_and_no_moment(preset):
    v = Vehicle.preset(preset)
    thrust, moment = v.wrench(v.hover_speeds())
    assert thrust == pytest.approx(v.mass * GRAVITY, rel=1e-12)
    np.testing.assert_allclose(moment, 0.0, atol=1e-15)
    state = np.concatenate([[0, 0, 0], [0, 0, 0], [1, 0, 0, 0], [0, 0, 0], v.hover_speeds()])
    np.testing.assert_allclose(multirotor_derivative(state, v.hover_speeds(), v), 0.0, atol=1e-12)


@pytest.mark.parametrize("frame", ["x", "+"])
@pytest.mark.parametrize("rotors", [4, 6, 8])
def test_symmetric_frames_allocate_every_wrench_exactly(frame, rotors):
    v = Vehicle.preset("hummingbird", frame=frame, rotors=rotors)
    assert v.rotor_positions.shape == (rotors, 3)
    np.testing.assert_allclose(np.hypot(*v.rotor_positions[:, :2].T), v.arm_length)
    np.testing.assert_allclose(v.allocation @ v.allocation_inverse, np.eye(4), atol=1e-12)
    assert np.sum(v.rotor_directions) == 0


def test_the_x_frame_numbers_rotors_as_rotorpy():
    d = 0.043 / np.sqrt(2)
    expected = [[d, d, 0], [d, -d, 0], [-d, -d, 0], [-d, d, 0]]  # rotorpy's r1 … r4
    np.testing.assert_allclose(frame_positions("x", 0.043, 4), expected, atol=1e-15)
    np.testing.assert_allclose(
        frame_positions("+", 1.0, 4), [[1, 0, 0], [0, -1, 0], [-1, 0, 0], [0, 1, 0]], atol=1e-15
    )


def test_moment_of_each_rotor_is_its_lever_arm_and_spin():
    v = Vehicle.preset("crazyflie")
    for i in range(4):
        speeds = np.zeros(4)
        speeds[i] = 1000.0
        thrust, moment = v.wrench(speeds)
        t_i = v.thrust_coefficient * 1e6
        r = v.rotor_positions[i]
        np.testing.assert_allclose(moment[:2], np.cross(r, [0, 0, t_i])[:2], rtol=1e-12)
        assert moment[2] == pytest.approx(v.rotor_directions[i] * v.moment_coefficient * 1e6)
        assert thrust == pytest.approx(t_i)


def test_rigid_body_rhs_falls_freely_and_turns_with_the_rotor_moment():
    v = Vehicle.preset("hummingbird")
    still = np.concatenate([[0, 0, 5], [1, 2, 3], [1, 0, 0, 0], [0, 0, 0], np.zeros(4)])
    d = multirotor_derivative(still, np.zeros(4), v)
    np.testing.assert_allclose(d[0:3], [1, 2, 3])
    np.testing.assert_allclose(d[V : V + 3], [0, 0, -GRAVITY])
    speeds = np.array([900.0, 800.0, 850.0, 700.0])
    state = np.concatenate([[0, 0, 0], [0, 0, 0], [1, 0, 0, 0], [0, 0, 0], speeds])
    d = multirotor_derivative(state, speeds, v)
    thrust, moment = v.wrench(speeds)
    np.testing.assert_allclose(d[W : W + 3], np.linalg.solve(v.inertia, moment), rtol=1e-12)
    assert d[V + 2] == pytest.approx(thrust / v.mass - GRAVITY, rel=1e-12)
    d = multirotor_derivative(state, speeds + 10.0, v)  # the motor lag
    np.testing.assert_allclose(d[ETA:], 10.0 / v.motor_time_constant)


def test_a_tilted_body_pushes_along_its_own_z_axis():
    v = Vehicle.preset("crazyflie")
    angle = 0.3  # roll about body x: body z leans towards −y
    q = [np.cos(angle / 2), np.sin(angle / 2), 0.0, 0.0]
    speeds = v.hover_speeds()
    state = np.concatenate([[0, 0, 0], [0, 0, 0], q, [0, 0, 0], speeds])
    d = multirotor_derivative(state, speeds, v)
    g = GRAVITY
    np.testing.assert_allclose(
        d[V : V + 3], [0, -g * np.sin(angle), g * np.cos(angle) - g], atol=1e-12
    )


def test_parasitic_drag_opposes_the_airspeed_quadratically():
    v = Vehicle.preset("hummingbird")

    def drag_acceleration(velocity, wind=(0, 0, 0)):
        state = np.concatenate([[0, 0, 0], velocity, [1, 0, 0, 0], [0, 0, 0], np.zeros(4)])
        with_drag = multirotor_derivative(state, np.zeros(4), v, wind, drag=True)
        return with_drag[V : V + 3] - multirotor_derivative(state, np.zeros(4), v)[V : V + 3]

    a = drag_acceleration([2.0, 0, 0])
    assert a[0] == pytest.approx(-v.drag[0] * 4.0 / v.mass) and a[1] == a[2] == 0
    np.testing.assert_allclose(drag_acceleration([4.0, 0, 0]), 4 * a)
    np.testing.assert_allclose(drag_acceleration([3.0, 1.0, 0], wind=(3.0, 1.0, 0)), 0.0)
    assert np.all(
        multirotor_derivative(
            np.concatenate([[0] * 6, [1, 0, 0, 0], [0] * 3, np.zeros(4)]), np.zeros(4), v
        )[Q : Q + 4]
        == 0
    )


def test_allocation_gives_up_yaw_before_roll_and_never_the_thrust():
    v = Vehicle.preset("crazyflie")
    record = v.as_record()
    speeds = np.empty(4)
    tau = np.array([1e-4, -5e-5, 2e-5])
    assert not allocate_thrusts(record, v.weight, tau, True, speeds)
    thrust, moment = v.wrench(speeds)
    assert thrust == pytest.approx(v.weight) and np.allclose(moment, tau, rtol=1e-10)
    big_yaw = np.array([1e-4, 0.0, 1.0])
    assert allocate_thrusts(record, v.weight, big_yaw, True, speeds)
    thrust, moment = v.wrench(speeds)
    assert thrust == pytest.approx(v.weight) and moment[0] == pytest.approx(1e-4)
    assert 0 < moment[2] < 1.0
    assert np.all(speeds <= v.speed_max) and np.all(speeds >= v.speed_min)


@pytest.mark.parametrize(
    ("overrides", "field"),
    [
        ({"speed_max": 500.0}, "speed_max"),
        ({"mass": 10.0}, "speed_max"),
        (
            {"rotor_positions": [[0.1, 0, 0], [-0.1, 0, 0], [0.2, 0, 0], [-0.2, 0, 0]]},
            "rotor_positions",
        ),
        ({"rotor_directions": [1, 1, 1, 1]}, "rotor_directions"),
        ({"rotor_directions": [1, -1, 0.5, -1]}, "rotor_directions"),
        ({"rotors": 3}, "rotors"),
        ({"speed_min": 3000.0}, "speed_min"),
    ],
)
def test_a_vehicle_that_cannot_fly_names_the_field(overrides, field):
    with pytest.raises(ValueError) as info:
        Vehicle.preset("crazyflie", **overrides)
    assert str(info.value).startswith(f"{field} "), info.value
