"""Streams spawned by index from one seed, for many indices at once.

Sweep sample j draws from ``numpy.random.default_rng(SeedSequence(seed,
spawn_key=(j,)))``, and run i's sensor noise is seeded from
``SeedSequence(seed, spawn_key=(i,))`` (:func:`prescribed.model.sensors.run_seeds`).
Building one such sequence costs about 15 µs and its generator as much again, most of
it in :class:`numpy.random.SeedSequence`'s hashing. :func:`seed_states` does that
hashing for a whole column of indices in a few array operations (NumPy's algorithm,
``bit_generator.pyx``, word for word); :func:`generators` hands out one PCG64 set to
each index's state in turn. Both check their first result against NumPy's own before
giving any, so a NumPy that seeds differently is noticed, not followed silently.
"""

from __future__ import annotations

from collections.abc import Iterator

import numpy as np

_INIT_A, _MULT_A = 0x43B0D7E5, 0x931E8875
_INIT_B, _MULT_B = 0x8B51F9DD, 0x58F38DED
_MIX_L, _MIX_R = 0xCA01F9DD, 0x4973F715
_MASK32, _MASK128 = 0xFFFFFFFF, (1 << 128) - 1
_POOL = 4
#: PCG64's 128-bit LCG multiplier (PCG_DEFAULT_MULTIPLIER_128).
_PCG_MULT = (2549297995355413924 << 64) + 4865540595714422341


def _words(n: int) -> list[int]:
    """``n`` as little-endian 32-bit words ([0] for 0), as SeedSequence splits it."""
    out = [n & _MASK32]
    n >>= 32
    while n:
        out.append(n & _MASK32)
        n >>= 32
    return out


class _Hash:
    """SeedSequence's ``hashmix`` with its running multiplier, over a column of words."""

    def __init__(self) -> None:
        self.const = _INIT_A

    def __call__(self, value: np.ndarray) -> np.ndarray:
        value = value ^ np.uint32(self.const)
        self.const = (self.const * _MULT_A) & _MASK32
        value = value * np.uint32(self.const)
        return value ^ (value >> np.uint32(16))


def _mix(x: np.ndarray, y: np.ndarray) -> np.ndarray:
    result = np.uint32(_MIX_L) * x - np.uint32(_MIX_R) * y
    return result ^ (result >> np.uint32(16))


def seed_states(seed: int, samples: np.ndarray) -> np.ndarray:
    """``SeedSequence(seed, spawn_key=(j,)).generate_state(4, uint64)`` for each j.

    Parameters
    ----------
    seed : int
        The sweep's seed, 0 ≤ seed < 2⁶³.
    samples : ndarray of int, shape (S,)
        Sample indices j, 0 ≤ j < 2³².

    Returns
    -------
    ndarray of uint64, shape (S, 4)

    Raises
    ------
    ValueError
        If the seed is negative or an index is outside [0, 2³²).
    RuntimeError
        If the first state differs from NumPy's own.
    """
    samples = np.asarray(samples, dtype=np.int64).reshape(-1)
    if seed < 0 or (samples.size and (samples.min() < 0 or samples.max() > _MASK32)):
        raise ValueError("the seed must be ≥ 0 and the indices in [0, 2**32)")
    run = _words(int(seed))
    run += [0] * (_POOL - len(run))  # padded to the pool size when there is a spawn key
    entropy = [np.full(samples.shape, w, dtype=np.uint32) for w in run]
    entropy.append(samples.astype(np.uint32))
    hashmix = _Hash()
    mixer = [hashmix(entropy[i]) for i in range(_POOL)]
    for src in range(_POOL):
        for dst in range(_POOL):
            if src != dst:
                mixer[dst] = _mix(mixer[dst], hashmix(mixer[src]))
    for src in range(_POOL, len(entropy)):
        for dst in range(_POOL):
            mixer[dst] = _mix(mixer[dst], hashmix(entropy[src]))
    const, words = _INIT_B, []
    for i in range(2 * 4):
        value = mixer[i % _POOL] ^ np.uint32(const)
        const = (const * _MULT_B) & _MASK32
        value = value * np.uint32(const)
        words.append(value ^ (value >> np.uint32(16)))
    low, high = np.stack(words[0::2], axis=1), np.stack(words[1::2], axis=1)
    states = low.astype(np.uint64) | (high.astype(np.uint64) << np.uint64(32))
    if samples.size:
        numpy_own = np.random.SeedSequence(seed, spawn_key=(int(samples[0]),))
        if not np.array_equal(numpy_own.generate_state(4, np.uint64), states[0]):
            raise RuntimeError(
                "numpy.random.SeedSequence hashes differently from "
                "prescribed.model.seeds: the streams cannot be reproduced"
            )
    return states


def pcg64_state(words) -> dict:
    """The ``PCG64.state`` that ``PCG64(seed_sequence)`` starts from, given the sequence's
    ``generate_state(4, uint64)`` (``pcg64_set_seed`` in NumPy's ``pcg64.c``)."""
    a, b, c, d = words
    initstate, initseq = (a << 64) | b, (c << 64) | d
    inc = ((initseq << 1) | 1) & _MASK128
    state = (inc + initstate) & _MASK128  # one step from 0, then + initstate
    state = (state * _PCG_MULT + inc) & _MASK128
    return {
        "bit_generator": "PCG64",
        "state": {"state": state, "inc": inc},
        "has_uint32": 0,
        "uinteger": 0,
    }


def generators(seed: int, samples) -> Iterator[np.random.Generator]:
    """For each index j of ``samples`` in turn, a generator in the state of
    ``default_rng(SeedSequence(seed, spawn_key=(j,)))``.

    It is one generator, set again for every index: draw from it before asking for the
    next. Raises RuntimeError if the first state differs from NumPy's own.
    """
    samples = np.asarray(samples, dtype=np.int64).reshape(-1)
    states = seed_states(seed, samples).tolist()  # Python ints, for the 128-bit arithmetic
    bits = np.random.PCG64()
    rng = np.random.Generator(bits)
    for k, words in enumerate(states):
        bits.state = pcg64_state(words)
        if k == 0:
            numpy_own = np.random.PCG64(np.random.SeedSequence(seed, spawn_key=(int(samples[0]),)))
            if numpy_own.state != bits.state:
                raise RuntimeError(
                    "numpy.random.SeedSequence or PCG64 seeds differently from "
                    "prescribed.model.seeds: sweep draws cannot be reproduced"
                )
        yield rng
