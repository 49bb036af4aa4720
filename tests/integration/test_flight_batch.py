"""Many flights at once: each run of a batch is the single flight, bit for bit."""

import numpy as np
import pytest

from prescribed.scenario import parse_scenario
from prescribed.sim.flight import METRICS
from prescribed.sim.flight_batch import simulate_flights

from .test_flight import _document


def _flights():
    """Six flights that differ in start, mass, wind stream, sensor noise and position gain."""
    rng = np.random.default_rng(7)
    docs = []
    for i in range(6):
        start = [1.0 + rng.uniform(-0.3, 0.3), rng.uniform(-0.3, 0.3), rng.uniform(-0.2, 0.2)]
        docs.append(
            _document(
                duration=1.0,
                initial={"position": start},
                vehicle={
                    "preset": "crazyflie",
                    "mass": 0.03 * (1 + 0.05 * i),
                    "drag": [2e-3, 2e-3, 4e-3],
                },
                plant={"model": "rigid-body", "drag": True},
                wind={
                    "kind": "dryden",
                    "mean": [0.5, 0.0, 0.0],
                    "sigma": [0.3, 0.3, 0.1],
                    "length_scale": [10.0, 10.0, 5.0],
                    "airspeed": 1.0,
                    "seed": i,
                },
                sensors={"attitude_noise": 1e-3 * (i % 2), "rate_noise": 1e-2 * (i % 2), "seed": i},
                position={"kind": "se3", "kp": [6.5, 6.5, 15.0 + i]},
            )
        )
    return [parse_scenario(d) for d in docs]


def test_every_run_of_a_batch_is_its_single_flight_bit_for_bit():
    flights = _flights()
    batch = simulate_flights(flights)
    assert batch.metrics.shape == (6, len(METRICS))
    singles = [f.simulate().metrics for f in flights]
    for i, single in enumerate(singles):
        assert batch.metrics_of(i) == single, i
    rmse = batch.metric("position_rmse")
    assert len(set(rmse.tolist())) == 6  # the runs differ: each got its own inputs
    assert batch.status == ["ok"] * 6


def test_a_run_does_not_depend_on_its_batch_or_the_thread_count():
    flights = _flights()
    whole = simulate_flights(flights, threads=2)
    order = [4, 1, 5, 0, 3, 2]
    shuffled = simulate_flights([flights[i] for i in order], threads=1)
    assert np.array_equal(shuffled.metrics, whole.metrics[order])
    alone = simulate_flights(flights[3:4])
    assert np.array_equal(alone.metrics[0], whole.metrics[3])


def test_a_batch_refuses_flights_that_cannot_share_a_loop():
    flights = _flights()
    longer = parse_scenario(_document(duration=2.0))
    with pytest.raises(ValueError, match="flight 1 differs from flight 0 in duration"):
        simulate_flights([flights[0], longer])
    px4 = parse_scenario(
        _document(
            duration=1.0,
            position={"kind": "px4-position"},
            plant={"model": "rigid-body", "drag": True},
        )
    )
    with pytest.raises(ValueError, match="kind of its position"):
        simulate_flights([flights[0], px4])
    with pytest.raises(ValueError, match="at least one flight"):
        simulate_flights([])
