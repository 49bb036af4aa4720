"""The wind protocol: a world-frame wind velocity w(t) as a block the loop calls by pointer.

A wind is a frozen dataclass registered with :func:`wind`, with a staticmethod::

    velocity(t, p, out)

that writes the wind velocity at time ``t`` (s) into ``out`` (3,), m/s, world
frame (x, y, z, z up): the air's velocity over the ground, so a vehicle's
airspeed is its velocity minus w. ``p`` is the record of the dataclass fields
(:mod:`prescribed.blocks.layout`). Built-in winds: :class:`ConstantWind`,
:class:`SinusoidWind`, the discrete :class:`Gust` and the seeded turbulence
:class:`Dryden`. Each is a smooth function of t alone, so every Runge-Kutta
stage sees the same field.

Dryden turbulence
-----------------
MIL-F-8785C and MIL-HDBK-1797 give the one-sided power
spectral densities of the longitudinal (u), lateral (v) and vertical (w) gust
velocities in frozen turbulence (Taylor's hypothesis: the pattern is carried
past the vehicle at airspeed V, so ω = Ω·V). In MIL-F-8785C's form, with the
one-sided PSD over ω ≥ 0 in (m/s)²/(rad/s):

    Φ_u(ω) = σ_u² (2 L_u / (π V)) / (1 + (L_u ω / V)²),                          (1)
    Φ_v(ω) = σ_v² (L_v / (π V)) (1 + 3 (L_v ω / V)²) / (1 + (L_v ω / V)²)²,       (2)

and Φ_w as Φ_v with σ_w, L_w; each integrates to σ² over [0, ∞). MIL-HDBK-1797
writes (2) with 2L for L (its L_v, L_w are half of MIL-F-8785C's): give
``length_scale`` in MIL-F-8785C's convention. The cumulative fractions of
variance below ω, with x = L ω / V, are

    F_u(x) = (2/π) arctan x,        F_v(x) = (1/π) (2 arctan x − x / (1 + x²)).   (3)

Realisation. Per axis, the field is a sum of K sinusoids of equal amplitude
with random phases φ_k ~ U[0, 2π) and frequencies drawn by stratified inverse
sampling of the PSD over the band [0, ω_max], ω_max = 2π·bandwidth:

    w(t) = mean + a Σ_k cos(ω_k t + φ_k),   ω_k = F⁻¹(F(ω_max) (k + r_k) / K),
    a = σ √(2 F(ω_max) / K),   r_k ~ U[0, 1).                                   (4)

Each sinusoid carries the variance of 1/K of the band, so the realisation's
variance is σ² F(ω_max) (:attr:`Dryden.band_variance`) and the power in any
band [ω_1, ω_2] is σ² (F(ω_2) − F(ω_1)) to within one sinusoid (a/√2 squared).
The draws come from ``numpy.random.SeedSequence(seed, spawn_key=(run,))``: the
same (seed, run) gives the same field, and each run of a batch its own one
(:meth:`Dryden.for_run`).

Limits. The spectrum of one realisation is a set of K lines: it matches the
PSD on bands holding many of them, not line by line, and for small K the
amplitude distribution is only close to Gaussian (central limit). Nothing
above ω_max is realised (a fraction 1 − F(ω_max) of σ², about 2V/(π L ω_max)
for u). The field depends on time only: the airspeed V is a parameter, fixed
for the run, not the vehicle's airspeed, and the gusts are the same over the
whole vehicle (no rotational turbulence). The u, v, w components are taken
along the world x, y, z axes.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace

import numpy as np

from .._checks import ArrayField, finite_vector, positive_scalar
from ..blocks.compile import CompiledBlock
from ..blocks.entry import RECORD
from ..blocks.spec import BlockSpec, Protocol

#: The wind protocol: ``velocity(t, p, out)``, ``out`` the wind velocity (3,), m/s.
WIND = Protocol("wind", "velocity", (("p", RECORD), ("out", 3)), outputs=("out",))

#: The C signature of a wind's entry point: void(double t, void* p, double* out).
ENTRY_TYPE = WIND.entry_type


@dataclass(frozen=True)
class WindSpec(BlockSpec):
    """How a wind class was registered (``compiled``: Numba or plain Python)."""


def wind(cls=None, *, compiled: bool = True):
    """Register a frozen dataclass with a ``velocity(t, p, out)`` staticmethod as a wind.

    The class gains ``__call__(t)`` (unless it has one), the wind at an array of
    times through its entry point, shape ``np.shape(t) + (3,)``, m/s.

    Raises
    ------
    TypeError
        If the class is not a frozen dataclass or has no suitable ``velocity``.
    """

    def register(target):
        WIND.register(target, WindSpec(compiled=bool(compiled)))
        if "__call__" not in target.__dict__:
            target.__call__ = _samples
        return target

    return register if cls is None else register(cls)


def _samples(self, t):
    """The wind velocity at times ``t`` (s), shape ``np.shape(t) + (3,)``, m/s."""
    return WIND.sample(compiled_wind(self), self, t)


def require_wind(obj):
    """Return ``obj`` if it is a registered wind instance, else a TypeError naming the fix."""
    if WIND.is_block(obj):
        return obj
    raise TypeError(
        "wind must be an instance of a class registered with @wind (ConstantWind, "
        f"SinusoidWind, Gust, Dryden), got {type(obj).__name__}"
    )


def compiled_wind(obj) -> CompiledBlock:
    """The compiled entry point of wind ``obj`` (compiled on first use, then reused)."""
    return WIND.compile(require_wind(obj))


def wind_velocity(obj, t) -> np.ndarray:
    """The wind velocity of ``obj`` at time ``t`` (s) through its entry point, (3,), m/s."""
    return _samples(obj, float(t))


#: Call the wind entry point at ``address`` from compiled code:
#: ``call_wind(address, t, p, out)``, ``p`` the record as uint8, ``out`` 3 floats.
call_wind = WIND.call


def _steady(block) -> None:
    """Check ``block.mean`` and copy it to ``steady``, the name compiled and Python code read
    (a record's ``mean`` would be NumPy's method under ``compiled=False``)."""
    mean = finite_vector(block.mean, "mean")
    object.__setattr__(block, "mean", mean)
    object.__setattr__(block, "steady", mean)


@wind
@dataclass(frozen=True, eq=False)
class ConstantWind:
    """A steady wind ``mean`` (3,), m/s, world frame: ``ConstantWind((4.0, 0.0, 0.0))``.

    (The field is not called ``velocity``: that is the protocol's function.)
    """

    mean: ArrayField = field(default=(0.0, 0.0, 0.0), metadata={"record": False})
    steady: np.ndarray = field(init=False, repr=False)

    def __post_init__(self) -> None:
        _steady(self)

    @staticmethod
    def velocity(t, p, out):
        """w = mean into ``out`` (3,)."""
        for i in range(3):
            out[i] = p.steady[i]


@wind
@dataclass(frozen=True, eq=False)
class SinusoidWind:
    """Per axis w_i = mean_i + A_i sin(2π f_i t + φ_i), m/s, world frame.

    Parameters
    ----------
    amplitude : array_like, shape (3,)
        A, m/s.
    frequency : array_like, shape (3,)
        f, Hz.
    phase : array_like, shape (3,)
        φ, rad.
    mean : array_like, shape (3,)
        Steady part, m/s.
    """

    amplitude: ArrayField = (1.0, 0.0, 0.0)
    frequency: ArrayField = (0.2, 0.0, 0.0)
    phase: ArrayField = (0.0, 0.0, 0.0)
    mean: ArrayField = field(default=(0.0, 0.0, 0.0), metadata={"record": False})
    steady: np.ndarray = field(init=False, repr=False)

    def __post_init__(self) -> None:
        for name in ("amplitude", "frequency", "phase"):
            object.__setattr__(self, name, finite_vector(getattr(self, name), name))
        _steady(self)

    @staticmethod
    def velocity(t, p, out):
        """w at ``t`` into ``out`` (3,)."""
        for i in range(3):
            out[i] = p.steady[i] + p.amplitude[i] * np.sin(
                2.0 * np.pi * p.frequency[i] * t + p.phase[i]
            )


@wind
@dataclass(frozen=True, eq=False)
class Gust:
    """The discrete 1 − cosine gust (MIL-F-8785C), on a steady ``mean``.

    w(t) = mean + (amplitude / 2)·(1 − cos(2π (t − start) / duration)) for
    start ≤ t ≤ start + duration, else mean: it peaks at ``amplitude`` at
    start + duration/2 and is C¹ (zero slope at both ends).

    Parameters
    ----------
    start : float
        Onset, s.
    duration : float
        Length of the gust, s (> 0); MIL-F-8785C writes it as a length d_m = V·duration.
    amplitude : array_like, shape (3,)
        Peak velocity per axis, m/s.
    mean : array_like, shape (3,)
        Steady wind outside the gust, m/s.
    """

    start: float = 1.0
    duration: float = 1.0
    amplitude: ArrayField = (3.0, 0.0, 0.0)
    mean: ArrayField = field(default=(0.0, 0.0, 0.0), metadata={"record": False})
    steady: np.ndarray = field(init=False, repr=False)

    def __post_init__(self) -> None:
        start = float(self.start)
        if not np.isfinite(start):
            raise ValueError(f"start must be finite, got {self.start!r}")
        object.__setattr__(self, "start", start)
        object.__setattr__(self, "duration", positive_scalar(self.duration, "duration"))
        object.__setattr__(self, "amplitude", finite_vector(self.amplitude, "amplitude"))
        _steady(self)

    @staticmethod
    def velocity(t, p, out):
        """w at ``t`` into ``out`` (3,)."""
        tau = (t - p.start) / p.duration
        shape = 0.5 * (1.0 - np.cos(2.0 * np.pi * tau)) if 0.0 <= tau <= 1.0 else 0.0
        for i in range(3):
            out[i] = p.steady[i] + p.amplitude[i] * shape


def dryden_psd(omega, sigma, length_scale, airspeed) -> np.ndarray:
    """Φ_u, Φ_v, Φ_w of eqs. (1)–(2) at angular frequencies ``omega`` (rad/s), one-sided.

    Returns shape ``np.shape(omega) + (3,)``, (m/s)²/(rad/s).
    """
    x = np.asarray(omega, dtype=float)[..., None] * np.asarray(length_scale) / airspeed
    scale = np.asarray(sigma) ** 2 * np.asarray(length_scale) / (np.pi * airspeed)
    longitudinal = 2.0 / (1.0 + x**2)
    transverse = (1.0 + 3.0 * x**2) / (1.0 + x**2) ** 2
    return scale * np.where(np.arange(3) == 0, longitudinal, transverse)


def dryden_fraction(omega, length_scale, airspeed) -> np.ndarray:
    """F_u, F_v, F_w of eq. (3): the fraction of each variance below ``omega`` (rad/s)."""
    x = np.asarray(omega, dtype=float)[..., None] * np.asarray(length_scale) / airspeed
    theta = np.arctan(x)
    return np.where(
        np.arange(3) == 0, 2.0 * theta / np.pi, (2.0 * theta - np.sin(2.0 * theta) / 2.0) / np.pi
    )


def _inverse_fraction(fraction, length_scale, airspeed) -> np.ndarray:
    """ω with F(ω) = ``fraction`` (K, 3), fractions in [0, 1), per axis (eq. 3 inverted)."""
    theta = np.empty_like(fraction)
    theta[:, 0] = np.pi * fraction[:, 0] / 2.0
    target = np.pi * fraction[:, 1:]
    guess = np.full_like(target, np.pi / 2)  # g(θ) = 2θ − sin 2θ / 2 − πF is convex, g(π/2) ≥ 0:
    for _ in range(60):  # Newton from the right converges monotonically
        step = (2.0 * guess - np.sin(2.0 * guess) / 2.0 - target) / (2.0 - np.cos(2.0 * guess))
        guess = guess - step
        if np.abs(step).max() < 1e-15:
            break
    theta[:, 1:] = guess
    return np.tan(theta) * airspeed / np.asarray(length_scale)


def _integer(value, name: str, low: int) -> int:
    if isinstance(value, bool) or not isinstance(value, int | np.integer) or value < low:
        raise ValueError(f"{name} must be an integer ≥ {low}, got {value!r}")
    return int(value)


@wind
@dataclass(frozen=True, eq=False)
class Dryden:
    """Seeded Dryden turbulence on a steady wind: a sum of sinusoids drawn from its PSD.

    See the module for the spectra (MIL-F-8785C, MIL-HDBK-1797), the realisation
    (eq. 4) and its limits. Per (seed, run) the field is fixed and a smooth
    function of t.

    Parameters
    ----------
    mean : array_like, shape (3,)
        Steady wind, m/s, world frame.
    sigma : array_like, shape (3,)
        σ_u, σ_v, σ_w, m/s (≥ 0), along world x, y, z.
    length_scale : array_like, shape (3,)
        L_u, L_v, L_w, m (> 0), MIL-F-8785C's convention.
    airspeed : float
        V, m/s (> 0): the speed at which the frozen pattern passes the vehicle.
    seed : int
        Root seed (≥ 0).
    components : int
        Sinusoids per axis K (≥ 1).
    bandwidth : float
        Highest frequency realised, Hz (> 0).
    run : int
        Which run's stream (:meth:`for_run`).

    Attributes
    ----------
    frequencies, phases : ndarray, shape (K, 3)
        ω_k (rad/s) and φ_k (rad) per axis.
    amplitude : ndarray, shape (3,)
        a of eq. (4) per axis, m/s.
    """

    mean: ArrayField = field(default=(0.0, 0.0, 0.0), metadata={"record": False})
    sigma: ArrayField = (1.5, 1.5, 0.75)
    length_scale: ArrayField = (65.0, 65.0, 10.0)
    airspeed: float = 5.0
    seed: int = 0
    components: int = 64
    bandwidth: float = 10.0
    run: int = 0
    frequencies: np.ndarray = field(init=False, repr=False)
    phases: np.ndarray = field(init=False, repr=False)
    amplitude: np.ndarray = field(init=False, repr=False)
    steady: np.ndarray = field(init=False, repr=False)

    def __post_init__(self) -> None:
        _steady(self)
        sigma = finite_vector(self.sigma, "sigma")
        if np.any(sigma < 0):
            raise ValueError(f"sigma must be ≥ 0, got {sigma.tolist()}")
        length_scale = finite_vector(self.length_scale, "length_scale")
        if np.any(length_scale <= 0):
            raise ValueError(f"length_scale must be > 0, got {length_scale.tolist()}")
        object.__setattr__(self, "sigma", sigma)
        object.__setattr__(self, "length_scale", length_scale)
        for name in ("airspeed", "bandwidth"):
            object.__setattr__(self, name, positive_scalar(getattr(self, name), name))
        for name, low in (("seed", 0), ("components", 1), ("run", 0)):
            object.__setattr__(self, name, _integer(getattr(self, name), name, low))
        rng = np.random.default_rng(np.random.SeedSequence(self.seed, spawn_key=(self.run,)))
        band = self.band_fraction
        strata = np.arange(self.components)[:, None] + rng.random((self.components, 3))
        fractions = band * strata / self.components
        frequencies = _inverse_fraction(fractions, length_scale, self.airspeed)
        phases = rng.uniform(0.0, 2 * np.pi, (self.components, 3))
        amplitude = sigma * np.sqrt(2.0 * band / self.components)
        for name, arr in (
            ("frequencies", frequencies),
            ("phases", phases),
            ("amplitude", amplitude),
        ):
            arr = np.ascontiguousarray(arr)
            arr.setflags(write=False)
            object.__setattr__(self, name, arr)

    @classmethod
    def low_altitude(cls, height: float, wind_at_20ft: float, airspeed: float, **options) -> Dryden:
        """MIL-F-8785C's low-altitude σ and L at ``height`` (m, 3 to 300 m) for a wind of
        ``wind_at_20ft`` (m/s) at 20 ft (6.1 m): light turbulence is 7.7 m/s (15 kn),
        moderate 15.4, severe 23.2.

        In feet: L_w = h, L_u = L_v = h / (0.177 + 0.000823 h)^1.2; σ_w = 0.1 W₂₀,
        σ_u = σ_v = σ_w / (0.177 + 0.000823 h)^0.4. ``options`` go to the class.
        """
        feet = positive_scalar(height, "height") / 0.3048
        if not 10.0 <= feet <= 1000.0:
            raise ValueError(
                f"height must be between 3.048 and 304.8 m (10 to 1000 ft), got {height!r}"
            )
        factor = 0.177 + 0.000823 * feet
        sigma_w = 0.1 * positive_scalar(wind_at_20ft, "wind_at_20ft", allow_zero=True)
        sigma_u = sigma_w / factor**0.4
        across = feet / factor**1.2 * 0.3048
        return cls(
            sigma=(sigma_u, sigma_u, sigma_w),
            length_scale=(across, across, height),
            airspeed=airspeed,
            **options,
        )

    @property
    def band_fraction(self) -> np.ndarray:
        """F(ω_max) per axis: the fraction of σ² the realisation holds (eq. 3), (3,)."""
        return dryden_fraction(2 * np.pi * self.bandwidth, self.length_scale, self.airspeed)

    @property
    def band_variance(self) -> np.ndarray:
        """The realisation's variance per axis, σ² F(ω_max), (m/s)², shape (3,)."""
        return np.asarray(self.sigma) ** 2 * self.band_fraction

    def psd(self, omega) -> np.ndarray:
        """Φ_u, Φ_v, Φ_w (eqs. 1–2) at ``omega`` (rad/s), shape ``np.shape(omega) + (3,)``."""
        return dryden_psd(omega, self.sigma, self.length_scale, self.airspeed)

    def for_run(self, run: int) -> Dryden:
        """The same turbulence with the stream of run ``run``."""
        return replace(self, run=int(run))

    @staticmethod
    def velocity(t, p, out):
        """w at ``t`` into ``out`` (3,): eq. (4)."""
        for i in range(3):
            total = 0.0
            for k in range(p.frequencies.shape[0]):
                total += np.cos(p.frequencies[k, i] * t + p.phases[k, i])
            out[i] = p.steady[i] + p.amplitude[i] * total


__all__ = [
    "WIND",
    "ConstantWind",
    "Dryden",
    "Gust",
    "SinusoidWind",
    "call_wind",
    "compiled_wind",
    "dryden_fraction",
    "dryden_psd",
    "require_wind",
    "wind",
    "wind_velocity",
]
