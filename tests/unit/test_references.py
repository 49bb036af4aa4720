"""References on the protocol: smoothed steps and waypoint splines, and a user's reference."""

import sys
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pytest

import prescribed as ps
from prescribed.model.reference_protocol import evaluate
from prescribed.scenario import ScenarioError, load_scenario

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"
sys.path.insert(0, str(EXAMPLES))
from my_references import FigureEight  # noqa: E402

REFERENCES = [
    ps.SmoothSteps(
        start=[0.0, 0.1, 0.0],
        times=[1.0, 3.0],
        levels=[[0.2, 0.1, 0.0], [0.2, -0.3, 0.4]],
        rise=0.7,
    ),
    ps.Waypoints(
        times=[0.0, 1.5, 3.0, 5.0],
        attitudes=[[0, 0, 0], [0.3, 0.1, 0.0], [0.0, -0.2, 0.5], [0.1, 0, 0]],
    ),
    FigureEight(),
    ps.BandLimitedNoise(std=[0.5, 0.2, 0.0], bandwidth=1.0, components=8, seed=4),
]


@pytest.mark.parametrize("ref", REFERENCES, ids=lambda r: type(r).__name__)
def test_derivatives_match_central_differences(rng, ref):
    h = 1e-6
    for t in rng.uniform(0.0, 6.0, 200):
        plus, minus, here = evaluate(ref, t + h), evaluate(ref, t - h), evaluate(ref, t)
        assert np.abs((plus[:3] - minus[:3]) / (2 * h) - here[3:6]).max() < 1e-6
        assert np.abs((plus[3:6] - minus[3:6]) / (2 * h) - here[6:9]).max() < 2e-5


def test_waypoint_spline_passes_through_the_points_and_is_c2_at_the_knots():
    ref = REFERENCES[1]
    for t, attitude in zip(ref.times, ref.attitudes, strict=True):
        assert np.allclose(evaluate(ref, t)[:3], attitude, rtol=0, atol=1e-14)
    for t in ref.times[1:-1]:
        left, right = evaluate(ref, t - 1e-9), evaluate(ref, t + 1e-9)
        assert np.abs(left[6:] - right[6:]).max() < 1e-6  # Θ̈d continuous
    assert np.array_equal(evaluate(ref, 10.0)[3:], np.zeros(6))  # held after the last point


def test_smooth_steps_reach_each_level_with_zero_rate_and_acceleration():
    ref = REFERENCES[0]
    settled = evaluate(ref, 3.0 + 0.7)
    assert np.allclose(settled[:3], [0.2, -0.3, 0.4], rtol=0, atol=1e-15)
    assert not settled[3:].any()


def test_plain_python_reference_equals_the_compiled_one():
    @ps.reference(compiled=False)
    @dataclass(frozen=True)
    class SlowEight:
        amplitude: float = 0.3
        frequency: float = 0.8

        @staticmethod
        def evaluate(t, p, out):
            FigureEight.evaluate(t, p, out)

    kwargs = {
        "plant": ps.Plant(),
        "controller": ps.PaperPPT(ts=2.0),
        "duration": 3.0,
        "initial": [0.3, 0.2, -0.4, 0, 0, 0],
    }
    fast = ps.simulate(reference=FigureEight(), **kwargs)
    slow = ps.simulate(reference=SlowEight(), **kwargs)
    assert np.allclose(fast.state, slow.state, rtol=0, atol=1e-12)
    assert np.allclose(fast.reference, slow.reference, rtol=0, atol=1e-15)


def test_scenario_reads_waypoints_from_a_csv_file():
    sc = load_scenario(EXAMPLES / "waypoints.toml")
    assert isinstance(sc.reference, ps.Waypoints) and sc.reference.times.tolist() == [0, 2, 4, 6, 8]
    res = sc.simulate()
    assert res.statuses() == [ps.Status.OK]
    assert np.allclose(res.reference[0, 4000], [0.0, -0.2, 0.5], rtol=0, atol=1e-14)


@pytest.mark.parametrize(
    ("table", "message"),
    [
        ('kind = "waypoints"\nfile = "nope.csv"', "reference.file: cannot read"),
        ('kind = "spiral"', "reference.kind: unknown kind 'spiral'"),
        (
            'kind = "sinusoid"\namplitude = [0.3, 0.3]\nfrequency = [1, 1, 0]',
            "reference.amplitude: must have 3 entries",
        ),
        (
            'kind = "steps"\nstart = [0, 0, 0]\ntimes = [2, 1]\nlevels = [[1, 0, 0], [0, 0, 0]]',
            "reference.times: must be strictly increasing finite times in s, one per row (2)",
        ),
    ],
)
def test_bad_reference_tables_name_the_key(tmp_path, table, message):
    text = (EXAMPLES / "waypoints.toml").read_text()
    text = text.replace(
        'kind = "waypoints"\nfile = "waypoints.csv"   # t,phi,theta,psi; relative to this file',
        table,
    )
    (tmp_path / "s.toml").write_text(text)
    with pytest.raises(ScenarioError) as info:
        load_scenario(tmp_path / "s.toml")
    assert str(info.value).startswith(message), str(info.value)


def test_band_limited_noise_has_its_variance_and_no_energy_above_the_band():
    noise = ps.BandLimitedNoise(std=[0.5, 0.2, 1.0], bandwidth=2.0, components=64, seed=1)
    assert np.all(noise.frequencies <= 2 * np.pi * 2.0) and np.all(noise.frequencies >= 0)
    t = np.arange(0.0, 2000.0, 0.05)
    values = noise(t)[0]
    assert np.allclose(values.std(axis=0), [0.5, 0.2, 1.0], rtol=0.1)
    assert np.abs(values.mean(axis=0)).max() < 0.05


def test_each_run_draws_its_own_noise_stream_whatever_the_batching():
    dist = ps.Disturbance(ps.BandLimitedNoise(std=[0.3, 0.3, 0.3], seed=9), "acceleration")
    kwargs = {
        "plant": ps.Plant(),
        "controller": ps.Backstepping(),
        "reference": ps.PAPER_REFERENCE,
        "duration": 2.0,
        "disturbance": dist,
    }
    x0 = np.tile([0.3, 0.2, -0.4, 0, 0, 0], (3, 1))
    batch = ps.simulate(initial=x0, **kwargs)
    assert not np.array_equal(batch.state[0], batch.state[1])  # different streams
    from prescribed.sim.metrics import MetricSpec
    from prescribed.sim.simulate import FixedStep, pack, run_packed

    packed = pack(
        kwargs["plant"],
        kwargs["controller"],
        kwargs["reference"],
        dist,
        x0[2],
        MetricSpec(),
        first_run=2,
    )
    alone = run_packed(packed, 2.0, FixedStep())
    assert np.array_equal(alone.state[0], batch.state[2])


def test_scenario_disturbance_kinds(tmp_path):
    base = (EXAMPLES / "pd.toml").read_text()
    start = base.index("[disturbance]")
    end = base.index("[controller]")
    for table, check in [
        (
            'kind = "noise"\nstd = [0.2, 0.2, 0.1]\nbandwidth = 1.5\nseed = 3\n'
            'enters = "acceleration"',
            lambda d: isinstance(d.signal, ps.BandLimitedNoise) and d.signal.bandwidth == 1.5,
        ),
        (
            'kind = "steps"\nstart = [0, 0, 0]\ntimes = [2.0]\nlevels = [[0.1, 0, 0]]',
            lambda d: isinstance(d.signal, ps.SmoothSteps) and d.enters.value == "torque",
        ),
        (
            'kind = "my_references:FigureEight"\namplitude = 0.1',
            lambda d: type(d.signal).__name__ == "FigureEight",
        ),
        ("", lambda d: d.is_zero),
    ]:
        text = base[:start] + ("[disturbance]\n" + table + "\n\n" if table else "") + base[end:]
        (tmp_path / "s.toml").write_text(text)
        (tmp_path / "my_laws.py").write_text((EXAMPLES / "my_laws.py").read_text())
        (tmp_path / "my_references.py").write_text((EXAMPLES / "my_references.py").read_text())
        sc = load_scenario(tmp_path / "s.toml")
        assert check(sc.disturbance), table
        assert sc.simulate().statuses() == [ps.Status.OK]


def test_bad_disturbance_tables_name_the_key(tmp_path):
    base = (EXAMPLES / "pd.toml").read_text()
    for old, new, message in [
        ('enters = "acceleration"', 'enters = "force"', "disturbance.enters: must be"),
        (
            'kind = "sinusoid"\namplitude = [-0.5',
            'kind = "gust"\namplitude = [-0.5',
            "disturbance.kind: unknown kind 'gust'",
        ),
    ]:
        (tmp_path / "s.toml").write_text(base.replace(old, new, 1))
        with pytest.raises(ScenarioError) as info:
            load_scenario(tmp_path / "s.toml")
        assert str(info.value).startswith(message), str(info.value)


@pytest.mark.parametrize(
    "signal",
    [ps.Sinusoid([0.5, 0.0, -0.2], [1.0, 2.0, 3.0], [0.1, 0, 1]), REFERENCES[3]],
    ids=lambda s: type(s).__name__,
)
def test_value_only_entry_agrees_with_evaluate(rng, signal):
    """The disturbance path calls ``value``; it must equal ``evaluate``'s first three entries."""
    import ctypes

    from prescribed.model.reference_protocol import ENTRY_TYPE, compiled_reference

    fast = compiled_reference(signal, values_only=True)
    assert fast.method == "value"
    row = fast.layout.row(signal)
    for t in rng.uniform(0, 50, 20):
        out = np.full(9, np.nan)
        ENTRY_TYPE(fast.address)(
            t, ctypes.c_void_p(row.ctypes.data), ctypes.c_void_p(out.ctypes.data)
        )
        assert np.allclose(out[:3], evaluate(signal, t)[:3], rtol=1e-13, atol=1e-14)
