"""What the law sees: the state delayed by whole control periods, plus Gaussian noise.

The noise comes from a counter-free SplitMix64 generator with Box-Muller,
seeded per run, so that results do not depend on threads or batch layout.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .._checks import positive_scalar
from .._jit import jit
from .seeds import seed_states

_GOLDEN = np.uint64(0x9E3779B97F4A7C15)
_MIX1 = np.uint64(0xBF58476D1CE4E5B9)
_MIX2 = np.uint64(0x94D049BB133111EB)
_S30, _S27, _S31, _S11 = np.uint64(30), np.uint64(27), np.uint64(31), np.uint64(11)
_UNIT = 1.0 / 9007199254740992.0  # 2⁻⁵³


@dataclass(frozen=True)
class Sensors:
    """Measurement model.

    Parameters
    ----------
    delay : int
        The law at t_k sees the state of t_{k−delay} (the initial state before that).
    attitude_noise : float
        Standard deviation of white Gaussian noise on Θ, rad.
    rate_noise : float
        Standard deviation of white Gaussian noise on ω, rad/s.
    seed : int
        Root seed; each run draws from its own stream (see :func:`run_seeds`).
    """

    delay: int = 0
    attitude_noise: float = 0.0
    rate_noise: float = 0.0
    seed: int = 0

    def __post_init__(self) -> None:
        if int(self.delay) != self.delay or self.delay < 0:
            raise ValueError(f"delay must be an integer ≥ 0, got {self.delay!r}")
        object.__setattr__(self, "delay", int(self.delay))
        positive_scalar(self.attitude_noise, "attitude_noise", allow_zero=True)
        positive_scalar(self.rate_noise, "rate_noise", allow_zero=True)
        if int(self.seed) != self.seed or self.seed < 0 or self.seed >= 2**63:
            raise ValueError(f"seed must be an integer in [0, 2**63), got {self.seed!r}")
        object.__setattr__(self, "seed", int(self.seed))

    def seeds_of(self, indices) -> np.ndarray:
        """The noise seed of each run index in ``indices`` (:func:`index_seeds`), shape (N,)
        of uint64; zeros when neither noise is drawn (the seeds are never read then)."""
        if self.attitude_noise == 0.0 and self.rate_noise == 0.0:
            return np.zeros(np.asarray(indices).reshape(-1).shape[0], dtype=np.uint64)
        return index_seeds(self.seed, indices)


PERFECT_SENSORS = Sensors()


def run_seeds(seed: int, runs: int, first: int = 0) -> np.ndarray:
    """Per-run generator seeds from ``numpy.random.SeedSequence(seed)`` spawned by run index.

    Run i's seed depends only on (seed, i), not on how runs are batched; the seeds of runs
    ``first``, …, ``first + runs − 1`` (:func:`index_seeds` of those indices).
    """
    return index_seeds(seed, np.arange(first, first + runs, dtype=np.int64))


def index_seeds(seed: int, indices) -> np.ndarray:
    """The generator seed of each run index in ``indices``, shape (N,) of uint64.

    The first word of ``SeedSequence(seed, spawn_key=(i,)).generate_state(1, uint64)``,
    hashed for all indices at once (:func:`prescribed.model.seeds.seed_states`).
    """
    indices = np.asarray(indices, dtype=np.int64).reshape(-1)
    if indices.size and 0 <= seed and indices.min() >= 0 and indices.max() < 2**32:
        return np.ascontiguousarray(seed_states(seed, indices)[:, 0])
    children = [np.random.SeedSequence(seed, spawn_key=(int(i),)) for i in indices]
    return np.array([c.generate_state(1, np.uint64)[0] for c in children], dtype=np.uint64)


@jit(inline="always")
def _splitmix(state):
    """Advance ``state`` (uint64 array of 1) and return 64 random bits."""
    state[0] += _GOLDEN
    z = state[0]
    z = (z ^ (z >> _S30)) * _MIX1
    z = (z ^ (z >> _S27)) * _MIX2
    return z ^ (z >> _S31)


@jit(inline="always")
def _uniform(state):
    """Uniform in (0, 1)."""
    return ((_splitmix(state) >> _S11) + 0.5) * _UNIT


@jit(inline="always")
def gaussian(state):
    """One standard normal draw (Box-Muller, cosine branch)."""
    u1 = _uniform(state)
    u2 = _uniform(state)
    return np.sqrt(-2.0 * np.log(u1)) * np.cos(2.0 * np.pi * u2)


@jit(inline="always")
def measure(sensor_p, history, k, rng_state, out):
    """The measured state at control instant k, written into ``out`` (shape (6,)).

    ``history`` is a ring buffer of true states, shape (delay + 1, 6), where
    the caller has stored x_k at row ``k % (delay + 1)``.
    """
    delay = sensor_p.delay
    measure_row(sensor_p, history, (k - min(delay, k)) % (delay + 1), rng_state, out)


@jit(inline="always")
def measure_row(sensor_p, history, row, rng_state, out):
    """:func:`measure` with the ring buffer's row of the delayed state given: x_{k−delay}
    (x_0 while k < delay) plus the noise, written into ``out`` (shape (6,))."""
    for j in range(6):
        out[j] = history[row, j]
    sa, sr = sensor_p.attitude_noise, sensor_p.rate_noise
    if sa > 0.0:
        for j in range(3):
            out[j] += sa * gaussian(rng_state)
    if sr > 0.0:
        for j in range(3, 6):
            out[j] += sr * gaussian(rng_state)
