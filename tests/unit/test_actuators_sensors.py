"""Rotors in the loop (allocation, limits, yaw priority, lag) and the sensor model."""

import dataclasses

import numpy as np
import pytest

import prescribed as ps
from prescribed.control.layout import records
from prescribed.model.actuators import RotorActuator, allocate, rotor_torque, speeds_at
from prescribed.model.rotors import RotorParams
from prescribed.model.sensors import Sensors, gaussian, run_seeds
from prescribed.scenario import load_scenario
from prescribed.sim.simulate import FixedStep, pack, run_packed
from prescribed.study.report import packaged_scenario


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
    normal = _record(RotorActuator(time_constant=0.0))
    assert allocate(normal, tau, speed)
    assert rotor_torque(normal, speed)[0] < 2.0 - 1e-6  # clipping costs roll too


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

    sc = dataclasses.replace(scenario, sensors=Sensors(delay=3), duration=0.5,
                             controller=ps.PaperPPT(ts=0.5))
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
