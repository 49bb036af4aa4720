"""Winds on their protocol: the gust's shape, Dryden's variance and spectrum, seeds, errors."""

import ctypes
import itertools

import numba
import numpy as np
import pytest

from prescribed.model.wind import (
    WIND,
    ConstantWind,
    Dryden,
    Gust,
    SinusoidWind,
    compiled_wind,
    dryden_fraction,
    dryden_psd,
    wind,
    wind_velocity,
)

TURBULENCE = {
    "sigma": (1.0, 0.8, 0.5),
    "length_scale": (30.0, 20.0, 10.0),
    "airspeed": 10.0,
    "components": 128,
    "bandwidth": 2.0,
}

WINDS = [
    ConstantWind((4.0, -1.0, 0.5)),
    SinusoidWind(
        amplitude=(1.0, 0.5, 0.2),
        frequency=(0.2, 0.5, 1.0),
        phase=(0.0, 1.0, 2.0),
        mean=(3.0, 0.0, 0.0),
    ),
    Gust(start=1.0, duration=2.0, amplitude=(3.0, 0.0, -1.0), mean=(1.0, 0.0, 0.0)),
    Dryden(mean=(2.0, 0.0, 0.0), seed=7, **TURBULENCE),
]


@pytest.mark.parametrize("block", WINDS, ids=lambda w: type(w).__name__)
def test_the_winds_compile_and_run_through_the_protocols_entry_point(block):
    made = WIND.compile(block)
    assert made.python is bool(numba.config.DISABLE_JIT)
    row, out = made.layout.row(block), np.full(3, np.nan)
    WIND.entry_type(made.address)(
        1.7, ctypes.c_void_p(row.ctypes.data), ctypes.c_void_p(out.ctypes.data)
    )
    assert np.all(np.isfinite(out))
    np.testing.assert_array_equal(out, wind_velocity(block, 1.7))


@pytest.mark.parametrize("block", WINDS, ids=lambda w: type(w).__name__)
def test_a_plain_python_wind_gives_the_compiled_field(block):
    cls = type(block)
    twin_cls = wind(compiled=False)(
        type(
            f"Python{cls.__name__}",
            (cls,),
            {"velocity": staticmethod(cls.__dict__["velocity"].__func__)},
        )
    )
    twin = object.__new__(twin_cls)
    twin.__dict__.update({k: v for k, v in block.__dict__.items() if not k.startswith("_")})
    assert compiled_wind(twin).python
    t = np.linspace(0.0, 5.0, 23)
    np.testing.assert_allclose(twin(t), block(t), rtol=0, atol=1e-13)


def test_constant_and_sinusoid_winds_are_their_formulas():
    t = np.linspace(0.0, 10.0, 41)
    assert np.all(ConstantWind((4.0, -1.0, 0.5))(t) == [4.0, -1.0, 0.5])
    block = WINDS[1]
    expected = block.mean + block.amplitude * np.sin(
        2 * np.pi * block.frequency * t[:, None] + block.phase
    )
    np.testing.assert_allclose(block(t), expected, rtol=0, atol=1e-14)


def test_the_gust_peaks_at_its_amplitude_half_way_and_lasts_its_duration():
    gust = Gust(start=1.0, duration=2.0, amplitude=(3.0, 0.0, -1.0), mean=(1.0, 0.0, 0.0))
    t = np.linspace(0.0, 4.0, 4001)  # 1 ms steps
    w = gust(t) - gust.mean
    peak = np.argmax(w[:, 0])
    assert t[peak] == pytest.approx(2.0, abs=1e-12)
    np.testing.assert_allclose(w[peak], [3.0, 0.0, -1.0], rtol=0, atol=1e-15)
    active = t[np.abs(w[:, 0]) > 0]
    assert active.min() == pytest.approx(1.001, abs=1e-9)
    assert active.max() == pytest.approx(2.999, abs=1e-9)
    assert not w[(t <= 1.0) | (t >= 3.0)].any()
    # C¹: the rate changes by at most max|ẅ|·dt = (A/2)(2π/duration)²·dt a step, ends included
    slope = np.diff(w[:, 0]) / 1e-3
    assert np.abs(np.diff(slope)).max() <= 1.001 * 1.5 * (2 * np.pi / 2.0) ** 2 * 1e-3


def test_dryden_sample_variance_matches_the_psd_over_a_long_window():
    """Over 8192 s (many times the longest correlation time L_u/V = 3 s) the sample variance of
    each axis is σ² F(ω_max) within 5 %, for each of three seeds."""
    for seed in (1, 2, 3):
        turbulence = Dryden(seed=seed, **TURBULENCE)
        w = turbulence(np.arange(0.0, 8192.0, 0.5))
        np.testing.assert_allclose(w.var(axis=0), turbulence.band_variance, rtol=0.05)
        assert np.abs(w.mean(axis=0)).max() < 0.05


def test_dryden_spectrum_matches_the_psd_band_by_band():
    """Welch's estimate of the power in eight octave-wide bands from 0.05 to 12 rad/s matches
    ∫Φ dω over the band on every axis within 10 % plus the power of 1.5 lines: the realisation
    is a line spectrum of K = 128 lines per axis, each of power σ² F(ω_max)/K, and stratified
    sampling puts the right number of them in any band to within one."""
    from scipy.signal import welch

    turbulence = Dryden(seed=5, **TURBULENCE)
    rate = 5.0  # Hz, above twice the 2 Hz band
    w = turbulence(np.arange(0.0, 6553.6, 1 / rate))
    f, density = welch(w, fs=rate, nperseg=4096, axis=0)  # one-sided, (m/s)²/Hz
    omega = 2 * np.pi * f
    line = turbulence.band_variance / TURBULENCE["components"]
    edges = np.geomspace(0.05, 12.0, 9)
    for low, high in itertools.pairwise(edges):
        inside = (omega >= low) & (omega < high)
        measured = density[inside].sum(axis=0) * (f[1] - f[0])
        expected = turbulence.sigma**2 * (
            dryden_fraction(high, (30.0, 20.0, 10.0), 10.0)
            - dryden_fraction(low, (30.0, 20.0, 10.0), 10.0)
        )
        assert np.all(np.abs(measured - expected) <= 0.1 * expected + 1.5 * line), (low, high)


def test_the_dryden_psd_integrates_to_sigma_squared_and_has_the_standard_shape():
    from scipy.integrate import quad

    def psd(omega, axis):
        return dryden_psd(omega, (1.0, 0.8, 0.5), (30.0, 20.0, 10.0), 10.0)[axis]

    for axis, variance in enumerate((1.0, 0.64, 0.25)):
        assert quad(psd, 0.0, np.inf, args=(axis,))[0] == pytest.approx(variance, rel=1e-8)
        below = quad(psd, 0.0, 0.7, args=(axis,))[0]  # eq. (3), the fraction below 0.7 rad/s
        fraction = dryden_fraction(0.7, (30.0, 20.0, 10.0), 10.0)[axis]
        assert below == pytest.approx(variance * fraction, rel=1e-10)
    low = dryden_psd(0.0, (1.0, 0.8, 0.5), (30.0, 20.0, 10.0), 10.0)
    np.testing.assert_allclose(
        low, [2 * 30 / (np.pi * 10), 0.64 * 20 / (np.pi * 10), 0.25 * 10 / (np.pi * 10)], rtol=1e-15
    )
    high = dryden_psd(1e6, (1.0, 1.0, 1.0), (30.0, 30.0, 30.0), 10.0)
    assert high[1] / high[0] == pytest.approx(1.5, rel=1e-6)  # 3/(πV)·V²/L vs 2/(πV)·V²/L


def test_the_same_seed_gives_the_same_field_and_another_seed_or_run_another():
    t = np.linspace(0.0, 50.0, 501)
    first = Dryden(seed=11, **TURBULENCE)
    np.testing.assert_array_equal(first(t), Dryden(seed=11, **TURBULENCE)(t))
    assert not np.allclose(first(t), Dryden(seed=12, **TURBULENCE)(t))
    assert not np.allclose(first(t), first.for_run(1)(t))
    np.testing.assert_array_equal(first.for_run(1)(t), Dryden(seed=11, run=1, **TURBULENCE)(t))


def test_dryden_is_continuous_in_time():
    turbulence = Dryden(seed=4, **TURBULENCE)
    rate_bound = turbulence.amplitude * np.abs(turbulence.frequencies).sum(axis=0)  # |ẇ| ≤
    t = np.linspace(10.0, 10.0 + 1e-3, 101)
    steps = np.abs(np.diff(turbulence(t), axis=0))
    assert np.all(steps <= rate_bound * 1e-5 * (1 + 1e-9))


def test_the_low_altitude_model_meets_the_isotropic_one_at_1000_ft():
    top = Dryden.low_altitude(304.8, 7.7, airspeed=10.0)
    np.testing.assert_allclose(top.sigma, 0.77, rtol=1e-12)
    np.testing.assert_allclose(top.length_scale, 304.8, rtol=1e-12)
    low = Dryden.low_altitude(10.0, 7.7, airspeed=5.0)
    assert low.sigma[0] > low.sigma[2] and low.length_scale[0] > low.length_scale[2] == 10.0


def _expect_one_line(build, message):
    with pytest.raises(ValueError) as info:
        build()
    text = str(info.value)
    assert text.startswith(message) and "\n" not in text, text


@pytest.mark.parametrize(
    ("build", "message"),
    [
        (lambda: Dryden(sigma=(1.0, -0.1, 0.5)), "sigma must be ≥ 0, got [1.0, -0.1, 0.5]"),
        (lambda: Dryden(length_scale=(30.0, 0.0, 10.0)), "length_scale must be > 0"),
        (lambda: Dryden(airspeed=0.0), "airspeed must be finite and > 0"),
        (lambda: Dryden(bandwidth=-1.0), "bandwidth must be finite and > 0"),
        (lambda: Dryden(components=0), "components must be an integer ≥ 1, got 0"),
        (lambda: Dryden(seed=-1), "seed must be an integer ≥ 0"),
        (lambda: Dryden(mean=(1.0, 2.0)), "mean must have 3 entries"),
        (lambda: Dryden.low_altitude(1000.0, 7.7, 5.0), "height must be between 3.048 and 304.8 m"),
        (lambda: Gust(duration=0.0), "duration must be finite and > 0"),
        (lambda: Gust(start=np.nan), "start must be finite"),
        (lambda: Gust(amplitude=(1.0, 0.0)), "amplitude must have 3 entries"),
        (lambda: SinusoidWind(frequency=(np.inf, 0.0, 0.0)), "frequency must be finite"),
        (lambda: ConstantWind((0.0, np.nan, 0.0)), "mean must be finite"),
    ],
)
def test_bad_parameters_are_refused_naming_the_field(build, message):
    _expect_one_line(build, message)


def test_a_compiled_loop_calls_a_wind_by_address():
    from prescribed.model.wind import call_wind

    @numba.njit
    def sample(address, times, record, out):
        for k in range(times.shape[0]):
            call_wind(address, times[k], record, out[k])

    for block in WINDS:
        made = compiled_wind(block)
        times, out = np.linspace(0.0, 5.0, 11), np.zeros((11, 3))
        sample(made.address, times, made.layout.row(block), out)
        np.testing.assert_array_equal(out, block(times))
