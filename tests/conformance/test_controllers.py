"""One suite over every controller: shapes, batch = singles, determinism, finiteness, rest.

Also: each law stabilises the paper's scenario (d as an acceleration, 1 kHz,
ideal actuator) to the steady error recorded here, and runs with rotors in
the loop. The closed-loop tests run on both plants, Euler and quaternion.
"""

import dataclasses

import numpy as np
import pytest

import prescribed as ps
from prescribed.control import CONTROLLERS
from prescribed.model.actuators import RotorActuator
from prescribed.scenario import load_scenario, packaged_scenario
from prescribed.study.compare import controller_for
from prescribed.testing import check_law, evaluate

NAMES = [n for n in CONTROLLERS if n != "none"]
# Steady max|z1| (rad, t ≥ 11 s) each default law reaches on paper-ts6-accel, ideal actuator,
# as measured; the assertion allows 10 % above it.
STEADY = {
    "paper-ppt": 0.0165,
    "backstepping": 0.0165,
    "cascade-pid": 0.0536,
    "smc": 0.00463,
    "finite-time": 0.000708,
    "fixed-time": 0.00133,
    "pt-scaling": 0.0193,
    "predefined-time": 0.00371,
    "pt-observer": 1.68e-7,
    "px4": 0.0909,
    "se3-attitude": 0.0561,
}


@pytest.fixture(scope="module")
def scenario():
    return load_scenario(packaged_scenario("paper-ts6-accel"))


PLANTS = ("euler", "quaternion")


def _on(scenario, plant_model):
    return dataclasses.replace(
        scenario, plant=dataclasses.replace(scenario.plant, model=plant_model)
    )


def _with(scenario, name, **changes):
    return dataclasses.replace(scenario, controller=controller_for(name, scenario), **changes)


def _states(rng, n):
    return np.column_stack(
        [rng.uniform([-1, -1.2, -1], [1, 1.2, 1], (n, 3)), rng.uniform(-2, 2, (n, 3))]
    )


@pytest.mark.parametrize("plant", PLANTS)
@pytest.mark.parametrize("name", NAMES)
def test_batch_shapes_and_batch_equals_singles(scenario, rng, name, plant):
    sc = _with(_on(scenario, plant), name, duration=7.0)
    x0 = _states(rng, 5)
    batch = sc.simulate(initial=x0)
    assert batch.state.shape == (5, 7001, 6) and batch.torque.shape == (5, 7001, 3)
    assert batch.metrics.shape[0] == 5 and batch.status.shape == (5,)
    for i in range(5):
        single = sc.simulate(initial=x0[i])
        for field in ("state", "torque", "metrics", "status", "rows"):
            assert np.array_equal(
                getattr(batch, field)[i], getattr(single, field)[0], equal_nan=True
            ), field


@pytest.mark.parametrize("name", NAMES)
def test_deterministic(scenario, name):
    sc = _with(scenario, name, duration=7.0)
    a, b = sc.simulate(), sc.simulate()
    assert np.array_equal(a.state, b.state) and np.array_equal(a.torque, b.torque)


@pytest.mark.parametrize("name", NAMES)
def test_finite_torque_on_finite_states(scenario, rng, name):
    law = controller_for(name, scenario)
    tau = np.empty(3)
    for _ in range(200):
        x = _states(rng, 1)[0]
        t = rng.uniform(0, 30)
        t = t if abs(t - 6.0) > 1e-6 else 7.0
        ref = np.concatenate(scenario.reference(t))
        tau[:] = evaluate(law, t, x, ref)
        assert np.all(np.isfinite(tau)), (name, x, t)


@pytest.mark.parametrize("name", NAMES)
def test_zero_error_at_rest_gives_zero_feedback(scenario, rng, name):
    """Θ = Θd, ω = 0, reference at rest: τ is the gyroscopic compensation, here zero."""
    law = controller_for(name, scenario)
    tau = np.empty(3)
    for _ in range(20):
        attitude = rng.uniform([-1, -1.2, -3], [1, 1.2, 3])
        ref = np.concatenate([attitude, np.zeros(6)])
        x = np.concatenate([attitude, np.zeros(3)])
        for t in (0.0, 2.0, 20.0):
            tau[:] = evaluate(law, t, x, ref)
            assert np.abs(tau).max() < 1e-15, (name, tau)


@pytest.mark.parametrize("plant", PLANTS)
@pytest.mark.parametrize("name", list(CONTROLLERS))
def test_check_law_passes_for_every_builtin_law(scenario, name, plant):
    check_law(controller_for(name, scenario), plant=_on(scenario, plant).plant)


#: Every built-in law with each observer attached (kinds "<kind>+eso", "<kind>+ndo").
OBSERVED = [f"{n}+{o}" for n in CONTROLLERS if n != "pt-observer" for o in ("eso", "ndo")]


@pytest.mark.parametrize("name", OBSERVED)
def test_check_law_passes_with_an_observer_attached(scenario, name):
    check_law(controller_for(name, scenario))


@pytest.mark.parametrize("plant", PLANTS)
@pytest.mark.parametrize("name", NAMES)
def test_stabilises_the_paper_scenario(scenario, name, plant):
    res = _with(_on(scenario, plant), name).simulate()
    m = res.metrics_of(0)
    assert m["status"] == "ok"
    late = np.abs(res.error[0, 11000:]).max()
    assert late <= 1.1 * STEADY[name], (name, late)
    assert late >= 0.5 * STEADY[name], (name, late)  # the recorded figure is still current


@pytest.mark.parametrize("plant", PLANTS)
@pytest.mark.parametrize("name", NAMES)
def test_runs_with_rotors_in_the_loop(scenario, name, plant):
    with_rotors = dataclasses.replace(_on(scenario, plant), actuator=RotorActuator())
    sc = _with(with_rotors, name)  # the law's models (inertia, motor lag) follow the vehicle
    res = sc.simulate()
    m = res.metrics_of(0)
    assert m["status"] == "ok" and m["saturation_time"] >= 0.0
    assert res.has_rotors and np.all(np.isfinite(res.motor_speed[0]))
    assert np.all(res.motor_speed[0] <= 750.0 + 1e-9) and np.all(res.motor_speed[0] >= 0.0)
    # what the plant received is what eq. (3) gives at the recorded speeds
    m_mix = sc.actuator.rotors.mixer_matrix()
    applied = (res.motor_speed[0] ** 2) @ m_mix[1:].T
    assert np.allclose(applied, res.applied_torque[0], rtol=1e-12, atol=1e-12)


@pytest.mark.parametrize(
    "law",
    [ps.FixedTime(), ps.PredefinedTime(), ps.PTScaling(ts=6.0), ps.PaperPPT(ts=6.0)],
    ids=lambda c: type(c).__name__,
)
def test_time_bounded_laws_settle_before_their_bound_without_disturbance(rng, law):
    """The designer's claim: from any state, settled (here within 1e-3 rad) by the bound."""
    bound = getattr(law, "settling_bound", None) or ps.deadline_of(law)
    x0 = _states(rng, 100)
    res = ps.simulate(
        plant=ps.Plant(),
        controller=law,
        reference=ps.PAPER_REFERENCE,
        initial=x0,
        duration=float(np.ceil(2 * bound)),
        method=ps.FixedStep(record_every=0),
        tol=1e-3,
    )
    settling = res.metrics[:, ps.METRIC_NAMES.index("settling_time")]
    assert np.all(res.status == 0)
    assert np.all(settling <= bound), settling.max()
