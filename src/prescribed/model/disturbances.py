"""Disturbance models and how they enter the plant.

Eq. (1) prints d_τ as a torque (N·m) added to τ. The Section IV study uses
amplitudes of 0.5 on an inertia of 0.039 kg·m², which as a torque is an angular
acceleration of about 12.8 rad/s². The other reading adds d directly to ω̇
(rad/s²). Both are available; :class:`DisturbanceInput` picks one.

d(t) is any block on the reference protocol (:mod:`.reference_protocol`), of
which the loop uses the value: a :class:`~.signals.Sinusoid`, a
:class:`~.signals.Constant`, :class:`~.waypoints.SmoothSteps`, the seeded
:class:`BandLimitedNoise`, or a user's ``@prescribed.reference`` class.
"""

from __future__ import annotations

import enum
from dataclasses import dataclass, field, replace

import numpy as np
from numpy.typing import ArrayLike

from .._checks import ArrayField, enum_member
from .reference_protocol import reference, require_reference
from .signals import ZERO_SIGNAL


class DisturbanceInput(enum.Enum):
    """Where d(t) enters eq. (1)."""

    TORQUE = "torque"  #: J ω̇ = … + τ + d, d in N·m (eq. 1 as printed)
    ACCELERATION = "acceleration"  #: ω̇ = … + d, d in rad/s²


@dataclass(frozen=True, eq=False)
class Disturbance:
    """An additive disturbance d(t) and its input.

    Parameters
    ----------
    signal : a reference-protocol block
        d(t), per axis (N·m for ``TORQUE``, rad/s² for ``ACCELERATION``).
    enters : DisturbanceInput or str
        ``"torque"`` or ``"acceleration"``.
    """

    signal: object = field(default=ZERO_SIGNAL)
    enters: DisturbanceInput = DisturbanceInput.TORQUE

    def __post_init__(self) -> None:
        try:
            require_reference(self.signal)
        except TypeError as exc:
            raise TypeError(str(exc).replace("reference must", "signal must", 1)) from None
        object.__setattr__(self, "enters", enum_member(DisturbanceInput, self.enters, "enters"))

    @property
    def is_zero(self) -> bool:
        """Whether d ≡ 0 (the zero constant)."""
        value = getattr(self.signal, "value", None)
        return type(self.signal) is type(ZERO_SIGNAL) and not np.any(value)

    def input_matrix(self, inertia: ArrayLike) -> np.ndarray:
        """Matrix B with ω̇ = … + B d: J⁻¹ for a torque, I for an acceleration, shape (3, 3)."""
        if self.enters is DisturbanceInput.TORQUE:
            return np.linalg.inv(np.asarray(inertia, dtype=float))
        return np.eye(3)

    def signal_for_run(self, run: int) -> object:
        """The signal of run ``run``: a seeded signal draws its own stream, others are shared."""
        draw = getattr(self.signal, "for_run", None)
        return self.signal if draw is None else draw(run)


NO_DISTURBANCE = Disturbance()
"""d = 0: no disturbance, the default of a scenario."""


@reference
@dataclass(frozen=True, eq=False)
class BandLimitedNoise:
    """Seeded band-limited random signal: a sum of sinusoids with random phases (multisine).

    Per axis, d(t) = offset + Σ_k a cos(ω_k t + φ_k) with K components,
    ω_k = 2π·bandwidth·(k + u_k)/K (one uniform draw u_k per frequency bin) and
    φ_k uniform in [0, 2π), a = std·√(2/K), so the variance is std² and the
    spectrum is flat up to ``bandwidth``. The value is a smooth function of t
    (exact derivatives, the same at every integration stage). Each run draws its
    own ω_k and φ_k from ``numpy.random.SeedSequence(seed, spawn_key=(run,))``
    (:meth:`for_run`), so a run's disturbance depends only on (seed, run).

    Parameters
    ----------
    std : array_like, shape (3,)
        Standard deviation per axis (N·m or rad/s²).
    bandwidth : float
        Highest frequency, Hz.
    components : int
        Number of sinusoids K per axis.
    seed : int
        Root seed.
    offset : array_like, shape (3,)
        Mean per axis.
    """

    std: np.ndarray
    bandwidth: float = 2.0
    components: int = 32
    seed: int = 0
    offset: ArrayField = (0.0, 0.0, 0.0)
    run: int = 0
    frequencies: np.ndarray = field(init=False, repr=False)
    phases: np.ndarray = field(init=False, repr=False)

    def __post_init__(self) -> None:
        from .._checks import finite_vector, positive_scalar

        object.__setattr__(self, "std", finite_vector(self.std, "std"))
        if np.any(self.std < 0):
            raise ValueError(f"std must be ≥ 0, got {self.std.tolist()}")
        object.__setattr__(self, "offset", finite_vector(self.offset, "offset"))
        object.__setattr__(self, "bandwidth", positive_scalar(self.bandwidth, "bandwidth"))
        for name, low in (("components", 1), ("seed", 0), ("run", 0)):
            value = getattr(self, name)
            if isinstance(value, bool) or int(value) != value or value < low:
                raise ValueError(f"{name} must be an integer ≥ {low}, got {value!r}")
            object.__setattr__(self, name, int(value))
        rng = np.random.default_rng(np.random.SeedSequence(self.seed, spawn_key=(self.run,)))
        k = np.arange(self.components)[:, None]
        bins = (k + rng.random((self.components, 3))) / self.components
        object.__setattr__(self, "frequencies", 2 * np.pi * self.bandwidth * bins)
        object.__setattr__(self, "phases", rng.uniform(0.0, 2 * np.pi, (self.components, 3)))

    def for_run(self, run: int) -> BandLimitedNoise:
        """The same noise with the stream of run ``run``."""
        return replace(self, run=int(run))

    @staticmethod
    def evaluate(t, p, out):
        """d, ḋ, d̈ at ``t`` into ``out`` (9,)."""
        scale = np.sqrt(2.0 / p.frequencies.shape[0])
        for i in range(3):
            v = 0.0
            dv = 0.0
            ddv = 0.0
            for k in range(p.frequencies.shape[0]):
                w = p.frequencies[k, i]
                arg = w * t + p.phases[k, i]
                c, s = np.cos(arg), np.sin(arg)
                v += c
                dv -= w * s
                ddv -= w * w * c
            a = p.std[i] * scale
            out[i] = p.offset[i] + a * v
            out[3 + i] = a * dv
            out[6 + i] = a * ddv

    @staticmethod
    def value(t, p, out):
        """d alone at ``t`` into ``out[0:3]``."""
        scale = np.sqrt(2.0 / p.frequencies.shape[0])
        for i in range(3):
            v = 0.0
            for k in range(p.frequencies.shape[0]):
                v += np.cos(p.frequencies[k, i] * t + p.phases[k, i])
            out[i] = p.offset[i] + p.std[i] * scale * v
