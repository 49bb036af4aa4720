"""PX4's position controller: equilibrium, limits, anti-windup, the integral and the filter."""

from dataclasses import dataclass

import numpy as np
import pytest

from prescribed.control.position import command, position
from prescribed.control.px4_position import (
    MEMORY_SIZE,
    PX4Position,
    body_z_to_euler,
    constrain_xy,
)
from prescribed.control.se3_attitude import SE3Attitude
from prescribed.model.attitude import rotation_matrix
from prescribed.model.rotors import GRAVITY
from prescribed.model.trajectories import Hover, evaluate, trajectory
from prescribed.model.vehicle import Vehicle
from prescribed.model.wind import ConstantWind
from prescribed.sim.flight import simulate_flight

CRAZYFLIE = Vehicle.preset("crazyflie")
HOVER = CRAZYFLIE.weight / CRAZYFLIE.max_thrust


def _controller(**changes):
    fields = {"max_thrust": CRAZYFLIE.max_thrust, "MPC_THR_HOVER": HOVER, **changes}
    return PX4Position(**fields)


def _state(position=(0.0, 0.0, 1.0), velocity=(0.0, 0.0, 0.0)):
    return np.concatenate([position, velocity, [1.0, 0, 0, 0], [0.0, 0, 0]])


def _target(position=(0.0, 0.0, 1.0), yaw=0.0):
    out = np.zeros(18)
    out[0:3], out[15] = position, yaw
    return out


def _thrust_axis(cmd):
    return rotation_matrix(cmd[1:4])[:, 2]


@pytest.mark.parametrize("derivatives", ["filter", "zero"])
def test_hovering_on_target_commands_the_weight_level(derivatives):
    pos = _controller(derivatives=derivatives)
    memory = np.zeros(MEMORY_SIZE)
    for k in range(5):  # the integral and the filter stay at rest
        cmd = command(pos, 0.01 * k, _state(), _target(), memory)
        assert cmd[0] == pytest.approx(CRAZYFLIE.weight, rel=1e-12)
        np.testing.assert_allclose(cmd[1:], 0.0, atol=1e-15)
    np.testing.assert_allclose(memory[0:3], 0.0, atol=1e-15)


@pytest.mark.parametrize("yaw", [0.0, 0.7, -2.5])
def test_the_attitude_points_the_thrust_along_the_acceleration_and_keeps_the_yaw(yaw):
    pos = _controller(MPC_XY_VEL_D_ACC=0.0)
    error = np.array([0.2, -0.1, 0.0])  # small enough for no limit to act
    cmd = command(pos, 0.0, _state(position=np.array([0, 0, 1.0]) - error), _target(yaw=yaw))
    acc = pos.MPC_XY_VEL_P_ACC * pos.MPC_XY_P * error  # a = k_v k_p e at rest
    axis = np.array([acc[0], acc[1], GRAVITY])  # MPC_ACC_DECOUPLE: g, not g + a_z
    np.testing.assert_allclose(_thrust_axis(cmd), axis / np.linalg.norm(axis), atol=1e-12)
    assert cmd[3] == pytest.approx(yaw, abs=1e-12)  # bodyzToAttitude keeps ψ_d exactly
    # the vertical thrust is the weight: u₁ b₃,z = m g
    assert cmd[0] * _thrust_axis(cmd)[2] == pytest.approx(CRAZYFLIE.weight, rel=1e-12)


def test_the_yaw_axis_helper_builds_a_rotation_with_the_thrust_axis():
    for b3 in ([0.3, -0.2, 1.0], [-0.5, 0.5, 0.4], [0.0, 0.0, 2.0]):
        angles = body_z_to_euler(*b3, 1.1)
        r = rotation_matrix(angles)
        np.testing.assert_allclose(r[:, 2], np.array(b3) / np.linalg.norm(b3), atol=1e-12)
        y_c = np.array([-np.sin(1.1), np.cos(1.1), 0.0])
        assert abs(r[:, 0] @ y_c) < 1e-12  # b₁ ⊥ y_C: the nose in the heading's plane


@pytest.mark.parametrize("error", [10.0, 100.0])
def test_a_position_step_saturates_the_velocity_set_point(error):
    """At rest the acceleration is k_v v_sp: beyond the limit, the same for any step."""
    pos = _controller(
        MPC_XY_VEL_MAX=1.0, MPC_Z_VEL_MAX_UP=0.5, MPC_Z_VEL_MAX_DN=0.25, MPC_XY_VEL_D_ACC=0.0
    )
    for direction, limit, gain in (
        ([1, 0, 0], 1.0, pos.MPC_XY_VEL_P_ACC),
        ([0, -1, 0], 1.0, pos.MPC_XY_VEL_P_ACC),
        ([0, 0, 1], 0.5, pos.MPC_Z_VEL_P_ACC),
        ([0, 0, -1], 0.25, pos.MPC_Z_VEL_P_ACC),
    ):
        target = np.array([0, 0, 1.0]) + error * np.array(direction)
        cmd = command(pos, 0.0, _state(), _target(target))
        force = cmd[0] * _thrust_axis(cmd) - CRAZYFLIE.weight * np.array([0, 0, 1.0])
        acc = force / CRAZYFLIE.mass
        # horizontally the vertical thrust is held; vertically T = T_h (1 + a_z/g)
        np.testing.assert_allclose(acc, gain * limit * np.array(direction), atol=1e-12)


def test_the_velocity_limit_holds_in_flight():
    """Without the velocity integral (which winds up while the vehicle speeds up and then
    carries it past the set-point for a while) the vehicle cruises at MPC_XY_VEL_MAX."""
    pos = _controller(MPC_XY_VEL_MAX=1.0, MPC_XY_VEL_I_ACC=0.0)
    law = SE3Attitude(inertia=CRAZYFLIE.inertia)
    initial = np.concatenate([_state(), CRAZYFLIE.hover_speeds()])
    result = simulate_flight(
        CRAZYFLIE,
        law,
        pos,
        Hover(position=(6.0, 0.0, 1.0)),
        initial,
        12.0,
        dt=0.001,
        position_every=10,
    )
    assert result.status == "ok"
    speed = np.hypot(result.column("vx"), result.column("vy"))
    cruise = (result.time > 2.5) & (result.time < 4.0)  # 6 m away at 1 m/s: still far
    np.testing.assert_allclose(speed[cruise], 1.0, atol=0.03)  # cruises at the limit …
    assert speed.max() < 1.05
    assert result.metrics["final_position_error"] < 0.05  # … and arrives


@pytest.mark.parametrize("tilt", [np.pi / 4, 0.3, np.pi / 2])
def test_the_tilt_limit_holds_for_a_huge_lateral_error(tilt):
    pos = _controller(MPC_TILTMAX_AIR=tilt)
    cmd = command(pos, 0.0, _state(), _target((1e4, -3e3, 1.0)))
    axis = _thrust_axis(cmd)
    angle = np.arccos(np.clip(axis[2], -1, 1))
    direction = np.array([1e4, -3e3]) / np.hypot(1e4, -3e3)
    np.testing.assert_allclose(axis[:2] / np.sin(angle), direction, atol=1e-9)
    assert cmd[0] * axis[2] == pytest.approx(CRAZYFLIE.weight, rel=1e-9)  # vertical first
    room = np.arccos(HOVER / pos.MPC_THR_MAX)  # the tilt at which ‖thr‖ reaches MPC_THR_MAX
    if tilt < room:  # the tilt limit binds
        assert angle == pytest.approx(tilt, abs=1e-9)
        assert cmd[0] < pos.MPC_THR_MAX * pos.max_thrust
    else:  # the thrust limit binds first, below the tilt limit
        assert angle == pytest.approx(room, abs=1e-9) and angle < tilt
        assert cmd[0] == pytest.approx(pos.MPC_THR_MAX * pos.max_thrust, rel=1e-12)


def test_thrust_limits_and_the_vertical_priority():
    low = _controller(MPC_THR_MIN=0.4, MPC_Z_VEL_MAX_DN=50.0)
    cmd = command(low, 0.0, _state(), _target((0, 0, -100.0)))
    assert cmd[0] == pytest.approx(0.4 * CRAZYFLIE.max_thrust, rel=1e-12)
    high = _controller(MPC_THR_MAX=0.6, MPC_Z_VEL_MAX_UP=50.0)
    cmd = command(high, 0.0, _state(), _target((0, 0, 100.0)))
    assert cmd[0] == pytest.approx(0.6 * CRAZYFLIE.max_thrust, rel=1e-12)
    # up and sideways at once: vertical first, MPC_THR_XY_MARG kept for the horizontal
    cmd = command(high, 0.0, _state(), _target((100.0, 0, 100.0)))
    thrust = cmd[0] * _thrust_axis(cmd) / CRAZYFLIE.max_thrust
    assert np.linalg.norm(thrust) == pytest.approx(0.6, rel=1e-12)
    assert np.hypot(*thrust[:2]) == pytest.approx(high.MPC_THR_XY_MARG, rel=1e-9)


def test_constrain_xy_gives_the_position_part_priority():
    np.testing.assert_allclose(constrain_xy(0.3, 0.0, 0.0, 0.4, 1.0), (0.3, 0.4))  # inside
    np.testing.assert_allclose(constrain_xy(3.0, 4.0, 1.0, 0.0, 2.0), (1.2, 1.6))  # v0 alone
    vx, vy = constrain_xy(0.6, 0.0, 0.0, 5.0, 1.0)  # v0 kept, v1 scaled to the circle
    assert vx == pytest.approx(0.6) and vy == pytest.approx(0.8)


def _hover_flight(pos, *, duration=40.0, wind=None, drag=False, vehicle=CRAZYFLIE):
    law = SE3Attitude(inertia=vehicle.inertia)
    initial = np.concatenate([_state(), vehicle.hover_speeds()])
    result = simulate_flight(
        vehicle,
        law,
        pos,
        Hover(position=(0.0, 0.0, 1.0)),
        initial,
        duration,
        wind=wind,
        drag=drag,
        dt=0.001,
        position_every=10,
    )
    assert result.status == "ok", result.metrics
    return result.record[-1, 1:4] - (0.0, 0.0, 1.0)


def test_the_integral_removes_the_hover_thrust_error():
    """A controller that thinks the vehicle 15 % lighter: without the integral it sits where
    k_v k_p e = g (T_true/T_h − 1) makes the missing thrust; with it, on target."""
    wrong = 0.85 * HOVER
    kw = {"MPC_THR_HOVER": wrong, "MPC_XY_VEL_I_ACC": 0.0}
    offset = _hover_flight(_controller(**kw, MPC_Z_VEL_I_ACC=0.0))
    p = PX4Position()
    expected = GRAVITY * (HOVER / wrong - 1) / (p.MPC_Z_VEL_P_ACC * p.MPC_Z_P)
    assert -offset[2] == pytest.approx(expected, rel=0.01)  # below the target
    assert abs(_hover_flight(_controller(**kw))[2]) < 1e-3 * expected


def test_the_integral_removes_the_offset_a_steady_wind_leaves():
    """Isotropic drag c ‖v_rel‖ v_rel in a 2 m/s wind: without the integral the vehicle sits
    downwind where m k_v k_p e = D; with it, on target."""
    vehicle = Vehicle.preset("crazyflie", drag=(2e-3, 2e-3, 2e-3))
    wind = ConstantWind(mean=(2.0, 0.0, 0.0))
    p = PX4Position()
    drag = 2e-3 * 2.0 * 2.0
    expected = drag / (vehicle.mass * p.MPC_XY_VEL_P_ACC * p.MPC_XY_P)
    offset = _hover_flight(
        _controller(MPC_XY_VEL_I_ACC=0.0, MPC_Z_VEL_I_ACC=0.0),
        wind=wind,
        drag=True,
        vehicle=vehicle,
    )
    assert offset[0] == pytest.approx(expected, rel=0.01)
    offset = _hover_flight(_controller(), wind=wind, drag=True, vehicle=vehicle, duration=60.0)
    assert abs(offset[0]) < 0.01 * expected


@trajectory
@dataclass(frozen=True)
class Weave:
    """A weave with turning yaw: accelerations that keep the set-point tilting."""

    scale: float = 1.0

    @staticmethod
    def evaluate(t, p, out):
        w = (1.3, 0.9, 0.7)
        for i in range(3):
            for k in range(3):
                out[3 * k + i] = p.scale * w[i] ** k * np.sin(w[i] * t + 0.4 * i + k * np.pi / 2)
        out[15] = 2.5 + 1.5 * np.sin(0.6 * t)  # crosses ±π: the filter wraps
        out[16] = 0.9 * np.cos(0.6 * t)


def test_the_filters_derivatives_match_finite_differences_of_its_attitude():
    pos = _controller(filter_frequency=20.0)
    h, steps = 1e-3, 3000
    memory = np.zeros(MEMORY_SIZE)
    rng = np.random.default_rng(5)
    outs = []
    for k in range(steps):  # off the trajectory: the feedback moves Θd too
        t = k * h
        traj = evaluate(Weave(), t)
        state = _state(traj[0:3] + 0.05 * np.sin(3.0 * t + np.arange(3)), traj[3:6])
        outs.append(command(pos, t, state, traj, memory))
    outs = np.array(outs)
    theta = np.unwrap(outs[:, 1:4], axis=0)
    rate, accel = outs[:, 4:7], outs[:, 7:10]
    late = slice(500, -1)  # after the start from rest
    assert np.abs(rate[late]).max() > 0.3  # the set-point does turn
    # central differences: Θ̇ is the derivative of Θ (Θ is C¹ across the samples)
    central = (theta[2:] - theta[:-2]) / (2 * h)
    np.testing.assert_allclose(
        central[499:], rate[1:-1][499:], atol=2e-3 * np.abs(rate[late]).max()
    )
    # Θ̈ jumps at each sample (the held input steps): (Θ, Θ̇, Θ̈) at t_k are the exact
    # derivatives, from the right, of the path the filter then follows, so a Taylor step
    # predicts t_{k+1} to O(h³) with Θ̈ and only to O(h²) without it
    step1 = theta[1:] - (theta[:-1] + h * rate[:-1])
    step2 = step1 - 0.5 * h * h * accel[:-1]
    jerk = pos.filter_frequency**2 * np.abs(rate).max() + 2 * pos.filter_frequency * (
        np.abs(accel).max()
    )  # a bound on |Θ⃛| between samples
    assert np.abs(step2[late]).max() <= 1.05 * jerk * h**3 / 6
    assert np.abs(step2[late]).max() < 0.3 * np.abs(step1[late]).max()
    rate_step1 = rate[1:] - rate[:-1]
    rate_step2 = rate_step1 - h * accel[:-1]
    assert np.abs(rate_step2[late]).max() <= 1.05 * jerk * h**2 / 2
    assert np.abs(rate_step2[late]).max() < 0.5 * np.abs(rate_step1[late]).max()
    k = int(rng.integers(600, steps - 2))
    rd = [rotation_matrix(outs[j, 1:4]) for j in (k - 1, k, k + 1)]
    skew = rd[1].T @ (rd[2] - rd[0]) / (2 * h)
    np.testing.assert_allclose(
        outs[k, 10:13], [skew[2, 1], skew[0, 2], skew[1, 0]], atol=2e-3 * np.abs(rate[late]).max()
    )


def test_zero_derivatives_are_pxs_set_point_with_the_trajectorys_yaw_rate():
    pos = _controller(derivatives="zero")
    traj = evaluate(Weave(), 1.0)
    cmd = command(pos, 1.0, _state(traj[0:3] + 0.1, traj[3:6]), traj)
    np.testing.assert_array_equal(cmd[4:10], [0, 0, traj[16], 0, 0, traj[17]])
    filtered = command(_controller(), 1.0, _state(traj[0:3] + 0.1, traj[3:6]), traj)
    np.testing.assert_allclose(filtered[1:4], cmd[1:4], atol=1e-12)  # the first call: at rest


@position(memory_size=2)
@dataclass(frozen=True)
class Counter:
    """Commands its call count as thrust: shows when the loop calls it and keeps its memory."""

    step: float = 1.0

    @staticmethod
    def command(t, state, traj, p, memory, out):
        memory[0] += p.step
        memory[1] = t
        out[0] = memory[0]
        for i in range(1, 13):
            out[i] = 0.0


def test_a_position_controllers_memory_lives_for_one_run_and_advances_at_its_rate():
    law = SE3Attitude(inertia=CRAZYFLIE.inertia)
    initial = np.concatenate([_state(), CRAZYFLIE.hover_speeds()])
    runs = [
        simulate_flight(
            CRAZYFLIE,
            law,
            Counter(),
            Hover(position=(0.0, 0.0, 1.0)),
            initial,
            0.05,
            dt=0.001,
            position_every=10,
        )
        for _ in range(2)
    ]
    thrust = runs[0].column("thrust")
    np.testing.assert_array_equal(thrust, np.arange(51) // 10 + 1)
    np.testing.assert_array_equal(runs[1].record, runs[0].record)  # fresh memory each run


@pytest.mark.parametrize(
    ("changes", "words"),
    [
        ({"MPC_XY_P": -0.1}, "MPC_XY_P must be finite and ≥ 0"),
        ({"MPC_Z_VEL_I_ACC": -1.0}, "MPC_Z_VEL_I_ACC must be finite and ≥ 0"),
        ({"MPC_XY_VEL_P_ACC": 0.0}, "MPC_XY_VEL_P_ACC must be finite and > 0"),
        ({"MPC_XY_VEL_MAX": float("nan")}, "MPC_XY_VEL_MAX must be finite"),
        ({"MPC_TILTMAX_AIR": 0.0}, "MPC_TILTMAX_AIR must be finite and > 0"),
        ({"MPC_TILTMAX_AIR": 45.0}, "MPC_TILTMAX_AIR must be in (0, π/2] rad"),
        ({"MPC_THR_MIN": 0.6, "MPC_THR_MAX": 0.5}, "MPC_THR_MIN must be below MPC_THR_MAX"),
        ({"MPC_THR_MAX": 1.5}, "MPC_THR_MAX must be at most 1"),
        ({"MPC_THR_HOVER": 0.95}, "MPC_THR_HOVER must be in [0.05, 0.9]"),
        ({"MPC_THR_HOVER": 0.5, "MPC_THR_MAX": 0.4}, "MPC_THR_HOVER must lie between"),
        ({"MPC_THR_XY_MARG": 0.8, "MPC_THR_MAX": 0.7}, "MPC_THR_XY_MARG must be at most"),
        ({"MPC_ACC_DECOUPLE": 1}, "MPC_ACC_DECOUPLE must be true or false"),
        ({"MPC_VELD_LP": "5"}, "MPC_VELD_LP must be a number"),
        ({"derivatives": "flatness"}, 'derivatives must be "filter" or "zero"'),
        ({"max_thrust": -1.0}, "max_thrust must be finite and > 0"),
    ],
)
def test_bad_parameters_name_the_field(changes, words):
    with pytest.raises(ValueError) as info:
        PX4Position(**changes)
    assert str(info.value).startswith(words), str(info.value)
