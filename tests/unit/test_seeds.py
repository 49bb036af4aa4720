"""Streams spawned by index: the column hashing is NumPy's SeedSequence and PCG64, bit for bit."""

import numpy as np
import pytest

from prescribed.model.seeds import generators, pcg64_state, seed_states
from prescribed.model.sensors import run_seeds

SEEDS = [0, 1, 11, 20261213, 2**32 - 1, 2**32, 2**63 - 1, 2**130 + 5]
INDICES = np.array([0, 1, 2, 3, 999, 4096, 2**31, 2**32 - 1, 12_345_678])


@pytest.mark.parametrize("seed", SEEDS)
def test_seed_states_are_what_seedsequence_generates(seed):
    states = seed_states(seed, INDICES)
    for j, words in zip(INDICES, states, strict=True):
        sequence = np.random.SeedSequence(seed, spawn_key=(int(j),))
        assert np.array_equal(sequence.generate_state(4, np.uint64), words)
        assert np.random.PCG64(sequence).state == pcg64_state(words.tolist())


def test_each_generator_draws_what_default_rng_of_its_sequence_draws():
    indices = [5, 0, 77, 5, 123_456]  # any order, repeats allowed
    draws = [
        (g.random(3).tolist(), g.standard_normal(2).tolist(), int(g.integers(7)))
        for g in generators(42, indices)
    ]
    for j, mine in zip(indices, draws, strict=True):
        rng = np.random.default_rng(np.random.SeedSequence(42, spawn_key=(j,)))
        assert mine == (
            rng.random(3).tolist(),
            rng.standard_normal(2).tolist(),
            int(rng.integers(7)),
        )


@pytest.mark.parametrize(("seed", "runs", "first"), [(7, 5, 0), (0, 3, 10), (2**40, 4, 2**32 - 4)])
def test_run_seeds_are_the_first_word_of_each_runs_sequence(seed, runs, first):
    expected = [
        np.random.SeedSequence(seed, spawn_key=(i,)).generate_state(1, np.uint64)[0]
        for i in range(first, first + runs)
    ]
    assert run_seeds(seed, runs, first).tolist() == [int(v) for v in expected]


def test_indices_outside_one_word_are_refused():
    with pytest.raises(ValueError, match="indices"):
        seed_states(1, np.array([2**32]))


def test_index_seeds_are_each_indexs_own_whatever_the_order():
    from prescribed.model.sensors import index_seeds

    indices = [9, 2, 2, 40, 0]
    expected = [int(run_seeds(13, 1, i)[0]) for i in indices]
    assert index_seeds(13, indices).tolist() == expected


def test_a_pack_with_run_indices_is_each_run_packed_as_that_run():
    import prescribed as ps
    from prescribed.sim.metrics import MetricSpec
    from prescribed.sim.simulate import pack

    sensors = ps.Sensors(rate_noise=0.01, seed=5)
    noise = ps.Disturbance(ps.BandLimitedNoise(std=[0.1, 0.2, 0.1], seed=3))
    args = (ps.Plant(), ps.PaperPPT(), ps.PAPER_REFERENCE, noise)
    batch = pack(*args, np.zeros((3, 6)), MetricSpec(), sensors=sensors, run_index=[7, 1, 4])
    for row, run in enumerate([7, 1, 4]):
        alone = pack(*args, np.zeros(6), MetricSpec(), sensors=sensors, first_run=run)
        assert batch.inputs.seeds[row] == alone.inputs.seeds[0]
        assert batch.inputs.disturbance[row].tobytes() == alone.inputs.disturbance[0].tobytes()
    with pytest.raises(ValueError, match=r"one index per run \(3\), got shape \(2,\)"):
        pack(*args, np.zeros((3, 6)), MetricSpec(), sensors=sensors, run_index=[0, 1])
