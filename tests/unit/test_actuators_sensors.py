"""Rotors in the loop (allocation, limits, yaw priority, lag) and the sensor model."""

import dataclasses

import numpy as np
import pytest

import prescribed as ps
from prescribed.control.layout import records
from prescribed.model.actuators import RotorActuator, allocate, rotor_torque, speeds_at
from prescribed.model.rotors import RotorParams
from prescribed.model.sensors import Sensors, gaussian, run_seeds
from prescribed.scenario import load_scenario, packaged_scenario
from prescribed.sim.simulate import FixedStep, pack, run_packed


def _record(actuator):
    """The record the loop reads of ``actuator``."""
    return records([actuator.as_record()])[0]


@pytest.fixture(scope="module")
def scenario():
    return load_scenario(packaged_scenario("paper-ts6-accel"))


def test_instant_wide_rotors_reproduce_the_ideal_actuator(scenario):
    wide = RotorActuator(RotorParams(speed_max=1e5), time_constant=0.0)
    ideal = scenario.simulate()
    rotor = dataclasses.replace(scenario, actuator=wide).simulate()
    assert rotor.metrics_of(0)["saturation_time"] == 0.0
    assert np.abs(rotor.applied_torque[0] - rotor.torque[0]).max() < 1e-12
    assert np.abs(rotor.state[0] - ideal.state[0]).max() < 1e-9


def test_allocation_is_exact_inside_the_limits_and_clips_outside():
    act = RotorActuator(time_constant=0.0)
    p = _record(act)
    speed = np.empty(4)
    assert not allocate(p, np.array([0.2, -0.1, 0.05]), speed)
    assert np.allclose(rotor_torque(p, speed), [0.2, -0.1, 0.05], atol=1e-12)
    assert allocate(p, np.array([50.0, 0.0, 0.0]), speed)
    assert speed.max() <= 750.0 and speed.min() >= 0.0


def test_low_yaw_priority_gives_up_yaw_first():
    """A feasible roll demand plus an infeasible yaw demand: 'low' keeps roll exact.

    At hover thrust the roll limit is 2 c_v l W_hover² ≈ 2.45 N·m (W² ≥ 0).
    """
    tau = np.array([2.0, 0.0, 1.0])
    speed = np.empty(4)
    low = _record(RotorActuator(time_constant=0.0, yaw_priority="low"))
    assert allocate(low, tau, speed)
    achieved = rotor_torque(low, speed)
    assert achieved[0] == pytest.approx(2.0, rel=1e-12) and 0.0 <= achieved[2] < 1.0
    normal = _record(RotorActuator(time_constant=0.0, yaw_priority="normal"))
    assert allocate(normal, tau, speed)
    assert rotor_torque(normal, speed)[0] < 2.0 - 1e-6  # clipping costs roll too


def test_authority_at_hover_is_what_the_speed_limits_leave_each_axis():
    """2 c_v l W_h² in roll and pitch, 4 c_τ W_h² in yaw, W_h² = m g / (4 c_v), and the
    motors at exactly their limits there."""
    act = RotorActuator(time_constant=0.0)
    r = act.rotors
    w2 = r.hover_thrust / (4 * r.lift_coefficient)
    expected = [2 * r.lift_coefficient * r.arm_length * w2] * 2 + [4 * r.drag_coefficient * w2]
    assert np.allclose(act.authority(), expected, rtol=1e-12)
    assert np.allclose(act.authority(), [2.4525, 2.4525, 0.75056], rtol=1e-4)
    p, speed = _record(act), np.empty(4)
    for axis in range(3):
        for sign in (1.0, -1.0):
            tau = np.zeros(3)
            tau[axis] = sign * act.authority()[axis] * (1 - 1e-9)
            assert not allocate(p, tau, speed)  # inside: exact
            assert np.allclose(rotor_torque(p, speed), tau, atol=1e-9)
            tau[axis] *= 1.01
            assert allocate(p, tau, speed)  # beyond: limited to the authority
            achieved = rotor_torque(p, speed)
            assert abs(achieved[axis]) == pytest.approx(act.authority()[axis], rel=1e-6)
    assert np.all(act.authority(thrust=4 * r.lift_coefficient * r.speed_max**2 * 1.01) == 0)


def test_px4_order_holds_thrust_then_roll_then_pitch_then_yaw(rng):
    """With 'low', whatever the demand, the thrust stays m·g and each axis keeps the sign
    and at most the size asked; an axis is cut only if every earlier one fits."""
    act = RotorActuator(time_constant=0.0)
    p, speed = _record(act), np.empty(4)
    m = act.rotors.mixer_matrix()
    for _ in range(300):
        tau = rng.uniform(-6, 6, 3) * rng.choice([0.1, 1.0], 3)
        allocate(p, tau, speed)
        wrench = m @ speed**2
        assert wrench[0] == pytest.approx(act.rotors.hover_thrust, rel=1e-12)
        achieved = wrench[1:]
        assert np.all(achieved * tau >= -1e-12) and np.all(np.abs(achieved) <= np.abs(tau) + 1e-9)
        cut = np.abs(achieved) < np.abs(tau) - 1e-9
        if cut.any():
            first = int(np.argmax(cut))
            assert np.allclose(achieved[:first], tau[:first], atol=1e-9)


def test_motor_lag_is_the_exact_first_order_response():
    p = _record(RotorActuator(time_constant=0.02))
    cmd, start, out = np.full(4, 500.0), np.full(4, 400.0), np.empty(4)
    h = 1e-6
    speeds_at(p, cmd, start, 0.0, out)
    assert np.array_equal(out, start)  # continuous at the command instant
    for t in (0.001, 0.01, 0.05):
        speeds_at(p, cmd, start, t, out)
        assert out[0] == pytest.approx(500.0 - 100.0 * np.exp(-t / 0.02), rel=1e-14)
        up, down = np.empty(4), np.empty(4)
        speeds_at(p, cmd, start, t + h, up)
        speeds_at(p, cmd, start, t - h, down)
        slope = (up[0] - down[0]) / (2 * h)  # Ẇ = (W_c − W) / T_m
        assert slope == pytest.approx((cmd[0] - out[0]) / 0.02, rel=1e-6)


def test_delay_feeds_the_law_the_state_of_k_minus_d(scenario):
    from prescribed.testing import evaluate

    sc = dataclasses.replace(
        scenario, sensors=Sensors(delay=3), duration=0.5, controller=ps.PaperPPT(ts=0.5)
    )
    res = sc.simulate()
    law = sc.controller
    tau = np.empty(3)
    for k in (0, 2, 3, 50, 400):
        t = k * 1e-3
        ref = np.concatenate(sc.reference(t))
        tau[:] = evaluate(law, t, res.state[0, max(k - 3, 0)], ref)
        assert np.array_equal(tau, res.torque[0, k])


def test_noise_is_seeded_per_run_and_independent_of_batching(scenario):
    noisy = Sensors(attitude_noise=1e-3, rate_noise=1e-2, seed=7)
    args = (scenario.plant, scenario.controller, scenario.reference, scenario.disturbance)
    spec = ps.MetricSpec(deadline=6.0)
    method = FixedStep(dt=1e-3)
    x0 = np.tile(scenario.initial, (4, 1))
    batch = run_packed(pack(*args, x0, spec, sensors=noisy), 1.0, method)
    for i in range(4):
        single = run_packed(pack(*args, x0[i], spec, sensors=noisy, first_run=i), 1.0, method)
        assert np.array_equal(single.state[0], batch.state[i])
    assert not np.array_equal(batch.state[0], batch.state[1])  # different streams
    assert np.array_equal(run_seeds(7, 3, first=1), run_seeds(7, 4)[1:])


def test_gaussian_generator_statistics():
    state = np.array([12345], dtype=np.uint64)
    draws = np.array([gaussian(state) for _ in range(100_000)])
    assert abs(draws.mean()) < 0.02 and abs(draws.std() - 1.0) < 0.02
    assert abs(np.mean(draws**4) - 3.0) < 0.1  # Gaussian kurtosis
