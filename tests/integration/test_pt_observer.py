"""pt-observer keeps the paper's claim under the printed disturbance (d as a torque, eq. 1).

The targets are those of the law's documentation: on Section IV with ts = 6 s and
12 s, 1 kHz RK4, ideal actuator; with sensor noise; with the controller's
inertia model 15 % off; from random initial states; with motors and a delay.
"""

import dataclasses

import numpy as np
import pytest

import prescribed as ps
from prescribed.control.pt_scaling import scaling_gain
from prescribed.scenario import load_scenario, packaged_scenario
from prescribed.testing import evaluate

CASES = [("paper-ts6", 6.0), ("paper-ts12", 12.0)]


def _scenario(name, ts, **changes):
    base = load_scenario(packaged_scenario(name))
    return dataclasses.replace(base, controller=ps.PTObserver(ts=ts), **changes)


@pytest.mark.parametrize("name,ts", CASES)
def test_converges_by_ts_and_stays_with_a_small_torque(name, ts):
    m = _scenario(name, ts).simulate().metrics_of(0)
    assert m["status"] == "ok"
    assert m["error_at_ts"] <= 1e-5 and m["error_after_ts"] <= 1e-5
    assert m["peak_torque"] <= 1.0


@pytest.mark.parametrize("name,ts", CASES)
def test_with_sensor_noise(name, ts):
    noisy = ps.Sensors(attitude_noise=1e-3, rate_noise=1e-2, seed=7)
    m = _scenario(name, ts, sensors=noisy).simulate().metrics_of(0)
    assert m["status"] == "ok"
    assert m["error_at_ts"] <= 1e-3 and m["error_after_ts"] <= 1e-3
    assert m["peak_torque"] <= 2.0


@pytest.mark.parametrize("scale", [0.85, 1.15])
def test_with_the_inertia_model_fifteen_percent_off(scale):
    plant = ps.Plant(inertia=np.array([0.039, 0.039, 0.071]) * scale)  # the law keeps J nominal
    m = _scenario("paper-ts6", 6.0, plant=plant).simulate().metrics_of(0)
    assert m["status"] == "ok"
    assert m["error_at_ts"] <= 1e-4 and m["error_after_ts"] <= 1e-4


def test_from_random_initial_states(rng):
    sc = _scenario("paper-ts6", 6.0, method=ps.FixedStep(dt=1e-3, record_every=0))
    x0 = np.column_stack(
        [rng.uniform([-1, -1.2, -1], [1, 1.2, 1], (200, 3)), rng.uniform(-2, 2, (200, 3))]
    )
    frame = sc.simulate(initial=x0).metrics_frame()
    assert (frame["status"] == "ok").all()
    assert frame["error_at_ts"].max() <= 1e-3
    assert np.percentile(frame["peak_torque"], 99) <= 3.0  # the target
    assert frame["peak_torque"].max() <= 1.5  # the docstring's figure (1.33 N·m over 1,000)


def test_with_motors_and_a_delay_when_the_observer_knows_the_motor_lag():
    sc = load_scenario(packaged_scenario("pt-observer-ts6-rotors"))
    assert sc.controller.observer_lag == 0.02  # the law's model of the motors follows the vehicle
    m = sc.simulate().metrics_of(0)
    assert m["status"] == "ok" and m["saturation_time"] == 0.0
    assert m["error_at_ts"] <= 1e-2
    # told the actuator is ideal, the observer takes the lag for a disturbance, and the loop fails
    blind = dataclasses.replace(sc, controller=dataclasses.replace(sc.controller, observer_lag=0.0))
    assert blind.simulate().metrics_of(0)["saturation_time"] > 1.0


def test_the_gain_is_bounded_and_frozen_near_ts():
    law = ps.PTObserver()
    ts, bound = law.ts, law.h / law.min_time_to_go
    times = np.concatenate(
        [np.linspace(0, ts, 10_001), ts - np.logspace(-15, -1, 200), np.linspace(ts, 30, 101)]
    )
    for t in times:
        gain, gain_rate = scaling_gain(t, ts, law.h, law.min_time_to_go, True)
        assert 0.0 < gain <= bound * (1 + 1e-15) and np.isfinite(gain_rate)
    # over the last δ the law is the same at every instant: the torque at ts − 1e-12 s equals
    # the torque at ts − δ/2 for the same state (a fresh observer each time, so f̂ = 0)
    x = np.array([0.2, -0.1, 0.3, 0.5, -0.2, 0.1])
    ref = np.zeros(9)
    assert np.array_equal(evaluate(law, ts - 1e-12, x, ref), evaluate(law, ts - 0.025, x, ref))
    assert not np.array_equal(evaluate(law, ts - 0.2, x, ref), evaluate(law, ts - 0.025, x, ref))
    unbounded = ps.PTScaling()
    assert not np.array_equal(
        evaluate(unbounded, ts - 1e-12, x, ref), evaluate(unbounded, ts - 0.025, x, ref)
    )
