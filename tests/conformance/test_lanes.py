"""The lane backend against the numba kernel: statuses equal, metrics and states to 1e-9.

The lanes are not bit-identical to the kernel (libmvec's sin, cos, exp and pow differ from
libm's by a few ulp); what they guarantee, and what these tests check, is: the same
status for every run of these batches and the same stopping instant, the continuous
metrics and the final state within :data:`RELATIVE` of the kernel's (relative to
max(|value|, 1), so that values near zero are compared absolutely), and threshold
metrics (settling and reach time) equal or one control period apart. A run that blows
up past 1e50 can stop for another reason on the two loops (the last bits decide whether
it overflows); the README gives the measured case.
"""

from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pytest

import prescribed as ps
from prescribed._jit import jit
from prescribed.control.registry import BUILTIN
from prescribed.scenario import load_scenario, packaged_scenario
from prescribed.sim.backends.lanes import compiler, lane_support, run_lanes
from prescribed.sim.metrics import METRIC_NAMES
from prescribed.sim.simulate import backend_for, pack, run_packed
from tests.requirements import require


@pytest.fixture(autouse=True)
def _needs_a_compiler():
    require(compiler() is not None, "no C compiler (cc or $CC) is installed: apt-get install gcc")


#: The stated accuracy of the lanes against the kernel (measured: about 1e-11 to 1e-10).
RELATIVE = 1e-9
#: With attitude noise a run of the paper law can grow after ts on the quaternion plant
#: (one of these 24 does, by 1e-15 → 6e-7 rad/s between 5.9 and 8 s; on the Euler plant it
#: diverges), amplifying rounding on both loops alike (measured: up to 7e-9 at 8 s).
NOISY = 1e-7
THRESHOLDS = ("settling_time", "reach_time")
NUMBA = ps.FixedStep(record_every=0, backend="numba")
LANES = ps.FixedStep(record_every=0, backend="lanes")


def _batch(name, x0, duration=None):
    sc = load_scenario(packaged_scenario(name))
    spec = ps.MetricSpec(deadline=sc.controller.ts)
    return pack(sc.plant, sc.controller, sc.reference, sc.disturbance, x0, spec), sc


def _states(rng, n):
    x0 = np.column_stack([rng.uniform(-1, 1, (n, 3)), rng.uniform(-2, 2, (n, 3))])
    x0[:, 1] *= 1.2
    return x0


def _final_states(batch, duration, substeps=1):
    """The kernel's state at the last instant each run reached (one recorded row per run)."""
    steps = round(duration / 1e-3)
    res = run_packed(
        batch, duration, ps.FixedStep(record_every=steps, backend="numba", substeps=substeps)
    )
    last = res.rows - 1
    rows = np.arange(batch.runs)
    if batch.quaternion_plant:
        return np.column_stack([res.quaternion[rows, last], res.state[rows, last, 3:]])
    return res.state[rows, last]


def _compare(batch, duration, substeps=1):
    """Worst relative difference of metrics and final states over the runs that completed;
    asserts statuses equal, and the instant each stopped run stopped."""
    steps = round(duration / 1e-3)
    numba = run_packed(
        batch, duration, ps.FixedStep(record_every=0, backend="numba", substeps=substeps)
    )
    metrics, status, final = run_lanes(
        batch, steps, ps.FixedStep(record_every=0, backend="lanes", substeps=substeps)
    )
    np.testing.assert_array_equal(status, numba.status)
    end = METRIC_NAMES.index("end_time")
    np.testing.assert_array_equal(metrics[:, end], numba.metrics[:, end])
    done = status == int(ps.Status.OK)  # a run blowing up amplifies every ulp: its status counts
    worst = 0.0
    for j, name in enumerate(METRIC_NAMES):
        a, b = metrics[done, j], numba.metrics[done, j]
        np.testing.assert_array_equal(np.isnan(a), np.isnan(b), err_msg=name)
        ok = ~np.isnan(b)
        diff = np.abs(a[ok] - b[ok])
        if name in THRESHOLDS:
            assert np.all((diff == 0) | np.isclose(diff, 1e-3, rtol=1e-6)), name
            continue
        worst = max(worst, float(np.max(diff / np.maximum(np.abs(b[ok]), 1.0), initial=0.0)))
    reference = _final_states(batch, duration, substeps)[done]
    diff = np.abs(final[done] - reference) / np.maximum(np.abs(reference), 1.0)
    worst = max(worst, float(np.max(diff[np.isfinite(reference)], initial=0.0)))
    return worst, status


@pytest.mark.parametrize("name", ["paper-ts6-accel", "paper-ts6-accel-quaternion"])
def test_paper_scenario_matches_the_kernel(name):
    sc = load_scenario(packaged_scenario(name))
    batch, _ = _batch(name, sc.initial)
    assert backend_for(batch, LANES) == ("lanes", None)
    assert backend_for(batch, ps.FixedStep(record_every=0)) == ("lanes", None)  # one run too
    worst, status = _compare(batch, 30.0)
    assert status.tolist() == [int(ps.Status.OK)]
    assert worst < RELATIVE


def test_random_batch_of_1000_matches_the_kernel(rng):
    batch, _ = _batch("paper-ts6-accel", _states(rng, 1000))
    worst, _ = _compare(batch, 8.0)
    assert worst < RELATIVE


@pytest.mark.parametrize("name", ["paper-ts6-accel", "paper-ts6-accel-quaternion"])
def test_runs_that_stop_leave_their_lane_without_touching_the_others(rng, name):
    x0 = _states(rng, 21)
    x0[3] = [0.1, 1.55, 0.0, 0.0, 40.0, 0.0]  # gimbal lock / law singular within steps
    x0[9] = [0.0, 0.0, 0.0, 1e6, -1e6, 1e6]  # spun up: diverges
    x0[17] = [0.2, -1.5, 0.3, 0.0, -30.0, 0.0]
    x0[5] = [0.0, 1.565, 0.0, 0.0, 0.0, 0.0]  # past π/2 − margin at t = 0
    batch, _ = _batch(name, x0)
    worst, status = _compare(batch, 8.0)
    assert worst < RELATIVE
    stop = ps.Status.LAW_SINGULAR if "quaternion" in name else ps.Status.GIMBAL_LOCK
    assert {int(ps.Status.OK), int(ps.Status.DIVERGED), int(stop)} <= set(status.tolist())
    # the healthy runs are what they are alone, in a batch without the stopped ones
    healthy = np.flatnonzero(status == int(ps.Status.OK))
    alone, _ = _batch(name, x0[healthy])
    metrics, _, _ = run_lanes(alone, 8000, LANES)
    together, _, _ = run_lanes(batch, 8000, LANES)
    np.testing.assert_array_equal(metrics, together[healthy])


def test_run_packed_uses_the_lanes_by_default_and_the_kernel_when_asked(rng):
    batch, _ = _batch("paper-ts6-accel", _states(rng, 16))
    assert backend_for(batch, NUMBA) == ("numba", None)
    auto = run_packed(batch, 4.0, ps.FixedStep(record_every=0))
    lanes = run_packed(batch, 4.0, LANES)
    np.testing.assert_array_equal(auto.metrics, lanes.metrics)
    np.testing.assert_array_equal(auto.status, lanes.status)


def test_a_run_gives_the_same_bits_in_any_batch_and_position(rng):
    x0 = _states(rng, 13)  # one full block and one of 5 padded
    batch, _ = _batch("paper-ts6-accel", x0)
    together, _, _ = run_lanes(batch, 4000, LANES)
    order = rng.permutation(13)
    shuffled, _, _ = run_lanes(_batch("paper-ts6-accel", x0[order])[0], 4000, LANES)
    np.testing.assert_array_equal(shuffled, together[order])
    for i in (0, 6, 12):
        alone, _, _ = run_lanes(_batch("paper-ts6-accel", x0[i : i + 1])[0], 4000, LANES)
        np.testing.assert_array_equal(alone[0], together[i])


def _sensitivity(batch_of, x0, duration, method):
    """How far the kernel's own metrics move when x0 moves by one ulp: the scale below
    which a difference of the lanes is rounding, not a different computation."""
    base = run_packed(batch_of(x0), duration, method)
    nudged = run_packed(batch_of(np.nextafter(x0, np.inf)), duration, method)
    done = (base.status == 0) & (nudged.status == 0)
    scale = np.maximum(np.abs(base.metrics[done]), 1.0)
    diff = np.abs(nudged.metrics[done] - base.metrics[done]) / scale
    return float(np.nanmax(np.where(np.isin(METRIC_NAMES, THRESHOLDS), 0.0, diff)))


@pytest.mark.parametrize("plant", ["paper-ts6-accel", "paper-ts6-accel-quaternion"])
@pytest.mark.parametrize(
    "sensors",
    [
        ps.Sensors(delay=2, attitude_noise=1e-3, rate_noise=1e-2, seed=5),
        ps.Sensors(rate_noise=2e-2, seed=3),
        ps.Sensors(delay=3),
    ],
)
def test_sensor_delay_and_noise_run_in_the_lanes_on_each_runs_stream(rng, plant, sensors):
    """The same SplitMix64 draws in the same order, the same ring buffer of states."""
    sc = load_scenario(packaged_scenario(plant))
    spec = ps.MetricSpec(deadline=sc.controller.ts)
    x0 = _states(rng, 24)

    def batch_of(x):
        return pack(sc.plant, sc.controller, sc.reference, sc.disturbance, x, spec, sensors=sensors)

    batch = batch_of(x0)
    assert backend_for(batch, ps.FixedStep(record_every=0)) == ("lanes", None)
    worst, _ = _compare(batch, 8.0)  # statuses equal, stopped runs stop at the same instant
    print(f"\n{plant}, {sensors}: lanes vs kernel {worst:.1e}")
    assert worst < NOISY


@pytest.mark.parametrize(
    "actuator",
    [
        ps.RotorActuator(ps.RotorParams(), time_constant=0.02),
        ps.RotorActuator(ps.RotorParams(), time_constant=0.0, yaw_priority="normal"),
    ],
)
def test_rotors_run_in_the_lanes_within_the_kernels_own_rounding(rng, actuator):
    """With rotors (allocation, limits, lag, two sub-steps) the metrics are as sensitive as
    the saturation switching makes them: the lanes stay within 10× the kernel's own change
    for one ulp of the initial state, and the statuses are equal."""
    sc = load_scenario(packaged_scenario("paper-ts6-accel-rotors"))
    spec = ps.MetricSpec(deadline=sc.controller.ts)
    method = ps.FixedStep(record_every=0, substeps=2, backend="numba")
    x0 = _states(rng, 24)

    def batch_of(x):
        return pack(
            sc.plant,
            sc.controller,
            sc.reference,
            sc.disturbance,
            x,
            spec,
            actuator=actuator,
            sensors=ps.Sensors(delay=1, rate_noise=1e-3),
        )

    batch = batch_of(x0)
    assert backend_for(batch, method) == ("numba", None)
    assert backend_for(batch, ps.FixedStep(record_every=0)) == ("lanes", None)
    worst, _ = _compare(batch, 8.0, substeps=2)
    sensitivity = _sensitivity(batch_of, x0, 8.0, method)
    print(f"\nrotors: lanes vs kernel {worst:.1e}, kernel vs one ulp of x0 {sensitivity:.1e}")
    assert worst <= 10 * max(sensitivity, 1e-12)


def test_what_the_lanes_do_not_cover_falls_back_with_a_reason(tmp_path, monkeypatch):
    sc = load_scenario(packaged_scenario("paper-ts6-accel"))
    spec = ps.MetricSpec(deadline=6.0)
    plain = pack(sc.plant, sc.controller, sc.reference, sc.disturbance, sc.initial, spec)
    assert "record_every" in lane_support(plain, ps.FixedStep(record_every=1))
    listy = _listy_law(tmp_path, monkeypatch)
    outside = pack(sc.plant, listy, sc.reference, sc.disturbance, np.tile(sc.initial, (9, 1)), spec)
    assert "outside what the lanes translate" in lane_support(outside, LANES)
    assert "a list" in lane_support(outside, LANES)
    assert backend_for(outside, ps.FixedStep(record_every=0))[0] == "numba"
    with pytest.raises(ValueError, match="lane backend cannot run"):
        backend_for(outside, LANES)
    res = run_packed(outside, 1.0, ps.FixedStep(record_every=0))  # auto: the kernel runs it
    assert res.statuses() == [ps.Status.OK] * 9


def _listy_law(tmp_path, monkeypatch):
    """A law the kernel runs but the translator refuses (it builds a list)."""
    (tmp_path / "lanes_listy_law.py").write_text(
        "from dataclasses import dataclass\n"
        "import prescribed as ps\n\n\n"
        "@ps.law\n@dataclass(frozen=True)\nclass Listy:\n    kp: float = 2.0\n\n"
        "    @staticmethod\n    def torque(t, x, ref, p, memory, tau):\n"
        "        gains = [p.kp, p.kp, p.kp]\n        for i in range(3):\n"
        "            tau[i] = -gains[i] * (x[i] - ref[i]) - x[3 + i]\n"
    )
    monkeypatch.syspath_prepend(str(tmp_path))
    from prescribed.control.registry import law_class

    return law_class("lanes_listy_law:Listy")()


def test_no_compiler_falls_back(monkeypatch):
    import prescribed.sim.backends.lanes as lanes

    monkeypatch.setattr(lanes, "compiler", lambda: None)
    sc = load_scenario(packaged_scenario("paper-ts6-accel"))
    batch, _ = _batch("paper-ts6-accel", sc.initial)
    assert "no C compiler" in lane_support(batch, ps.FixedStep(record_every=0))
    with pytest.raises(ValueError, match="backend must be"):
        ps.FixedStep(backend="simd")


def test_a_sweep_on_the_lanes_gives_the_kernels_statuses_and_metrics(tmp_path):
    """``backend = "auto"`` in a sweep file: the same rows as the numba kernel, to 1e-9."""
    from prescribed.study.sweep import load_sweep
    from prescribed.study.sweep_exec import run_sweep

    base = (
        (
            Path(__file__).resolve().parents[2]
            / "src"
            / "prescribed"
            / "scenarios"
            / "paper-ts6-accel.toml"
        )
        .read_text()
        .replace("duration = 30.0", "duration = 7.0")
    )
    (tmp_path / "base.toml").write_text(base)
    tables = {}
    for backend in ("numba", "auto"):
        (tmp_path / f"{backend}.toml").write_text(f"""
runs = 16
seed = 4
scenario = "base.toml"
backend = "{backend}"
[vary]
"initial.attitude" = {{ uniform = [[-1.0, -1.2, -1.0], [1.0, 1.2, 1.0]] }}
""")
        tables[backend] = run_sweep(
            load_sweep(tmp_path / f"{backend}.toml"), tmp_path / backend, progress=False
        )
    a, b = tables["numba"], tables["auto"]
    assert list(a["status"]) == list(b["status"])
    for name in ("error_at_ts", "steady_error", "peak_torque", "iae"):
        assert np.allclose(a[name], b[name], rtol=1e-9, atol=1e-15, equal_nan=True), name


#: Every built-in law (but the zero torque), two of them observed: on the lanes and the kernel.
KINDS = (*(kind for kind in BUILTIN if kind != "none"), "backstepping+eso", "smc+ndo")
#: Metrics of the error and the torque's size. The chattering metric (Σ|Δτ| / T) and the
#: per-axis torque peaks of the laws with |s|^p (p < 1) and sign terms switch with the
#: last bits of s near the surface, on either loop: for predefined-time a one-ulp change of
#: x0 moves the kernel's own chattering by 1.7e-4 (the lanes: 9e-4).
SMOOTH = ("error_at_ts", "steady_error", "iae", "torque_energy", "error_after_ts")


@pytest.mark.parametrize("kind", KINDS)
def test_every_built_in_law_runs_on_the_lanes_as_on_the_kernel(rng, kind):
    from prescribed.scenario.laws import build_controller

    sc = load_scenario(packaged_scenario("paper-ts6-accel"))
    law = build_controller({"kind": kind}, sc.plant, sc.duration)
    batch = pack(
        sc.plant,
        law,
        sc.reference,
        sc.disturbance,
        _states(rng, 16),
        ps.MetricSpec(deadline=sc.deadline),
    )
    assert backend_for(batch, ps.FixedStep(record_every=0)) == ("lanes", None)
    kernel = run_packed(batch, 7.0, NUMBA)
    lanes = run_packed(batch, 7.0, LANES)
    np.testing.assert_array_equal(lanes.status, kernel.status)
    done = kernel.status == int(ps.Status.OK)
    for name in SMOOTH:
        j = METRIC_NAMES.index(name)
        a, b = lanes.metrics[done, j], kernel.metrics[done, j]
        np.testing.assert_array_equal(np.isnan(a), np.isnan(b), err_msg=name)
        ok = ~np.isnan(b)
        assert np.all(np.abs(a[ok] - b[ok]) <= 1e-6 * np.maximum(np.abs(b[ok]), 1.0)), name


def test_a_compiler_that_refuses_gccs_flags_builds_the_portable_lanes(tmp_path, monkeypatch, rng):
    """A C99 compiler without GCC's options (here gcc behind a wrapper that refuses them,
    as clang refuses -fdisable-tree-sincos) still builds the lanes, with the same results."""
    import shutil

    import prescribed.sim.backends.lanes as lanes

    gcc = shutil.which("gcc")
    require(gcc is not None, "the wrapper needs gcc: apt-get install gcc")
    wrapper = tmp_path / "strict-cc"
    wrapper.write_text(
        '#!/bin/sh\nfor a in "$@"; do case "$a" in -fdisable-tree-sincos|'
        f'-fopenmp) echo "error: unknown option $a" >&2; exit 1;; esac; done\n'
        f'exec {gcc} "$@"\n'
    )
    wrapper.chmod(0o755)
    monkeypatch.setenv("CC", str(wrapper))
    lanes._library.cache_clear()
    try:
        batch, _ = _batch("paper-ts6-accel", _states(rng, 12))
        assert lane_support(batch, LANES) is None
        portable, status, _ = run_lanes(batch, 3000, LANES)
        monkeypatch.delenv("CC")
        lanes._library.cache_clear()
        usual, usual_status, _ = run_lanes(batch, 3000, LANES)
    finally:
        lanes._library.cache_clear()
    np.testing.assert_array_equal(status, usual_status)
    np.testing.assert_allclose(portable, usual, rtol=1e-9, atol=1e-12)


def _observed_batch(variants, x0):
    """One batch whose run i flies ``variants[i % len(variants)]`` (an observed law) from
    ``x0[i]``."""
    from prescribed.sim.simulate import stack

    sc = load_scenario(packaged_scenario("paper-ts6-accel"))
    spec = ps.MetricSpec(deadline=sc.deadline)
    return stack(
        [
            pack(
                sc.plant,
                variants[i % len(variants)],
                sc.reference,
                sc.disturbance,
                x0[i : i + 1],
                spec,
            )
            for i in range(len(x0))
        ]
    )


def _observer_variants():
    """Backstepping with the ESO of each order and with the NDO: one law class, so one
    batch, but four integer-field values and so four lane libraries."""
    import dataclasses

    from prescribed.control.disturbance_observers import ObserverKind
    from prescribed.scenario.laws import build_controller

    sc = load_scenario(packaged_scenario("paper-ts6-accel"))
    law = build_controller({"kind": "backstepping+eso"}, sc.plant, sc.duration)
    return [
        *(dataclasses.replace(law, observer_order=n) for n in (2, 3, 4)),
        dataclasses.replace(law, observer=ObserverKind.NDO),
    ]


def test_a_batch_mixing_observer_orders_and_kinds_gives_each_run_its_own_bits(rng):
    """Runs of four observers interleaved in one batch: each is the kernel's run to
    RELATIVE, and has the bits it has alone (its library depends on its fields only)."""
    variants = _observer_variants()
    x0 = _states(rng, 19)
    batch = _observed_batch(variants, x0)
    assert lane_support(batch, LANES) is None
    worst, _ = _compare(batch, 4.0)
    assert worst < RELATIVE
    together, _, final = run_lanes(batch, 4000, LANES)
    for i in (0, 5, 10, 15, 18):
        alone, _, alone_final = run_lanes(
            _observed_batch([variants[i % 4]], x0[i : i + 1]), 4000, LANES
        )
        np.testing.assert_array_equal(alone[0], together[i])
        np.testing.assert_array_equal(alone_final[0], final[i])


def test_lanes_that_must_recompute_the_observer_agree_with_the_kernel_beside_those_that_do_not(rng):
    """The observer's coefficients are computed when the period differs from the one they
    were made for. Runs whose memory starts with them made for Δt = 1 ms keep them, runs
    whose memory holds them for 0.5 ms (zeros otherwise) recompute them at the first
    period: in one block, the lanes that leave the vector pass for that step and those
    that stay in it each match the kernel, and the bits each has alone."""
    from prescribed.control import disturbance_observers as obs

    variants = _observer_variants()
    x0 = _states(rng, 16)
    batch = _observed_batch(variants, x0)
    for i in range(batch.runs):
        law = variants[i % 4]
        kind = 1 if law.observer is obs.ObserverKind.NDO else 0
        period = 1e-3 if i % 2 else 0.5e-3
        memory = batch.inputs.memory[i]
        n = 1 if kind == 1 else law.observer_order
        obs._coefficients(kind, n, law.observer_bandwidth, period, memory)
        memory[obs.M_KEY], memory[obs.M_KEY + 1] = period, law.observer_bandwidth
    worst, _ = _compare(batch, 3.0)
    assert worst < RELATIVE
    together, _, _ = run_lanes(batch, 3000, LANES)
    for i in (2, 3):
        alone = _observed_batch([variants[i % 4]], x0[i : i + 1])
        alone.inputs.memory[0] = batch.inputs.memory[i]
        metrics, _, _ = run_lanes(alone, 3000, LANES)
        np.testing.assert_array_equal(metrics[0], together[i])


def _guarded(n, x):
    return 1.0 if n < 3 and x[n] > 0.0 else 0.0


def _chained(k, x):
    return 1.0 if k < 3 < x[k] and x[k] < 5.0 else 0.0


def _unguarded(a, b, x):
    return 1.0 if (x[0] > a and b < 1.0) or (x[0] < -a and not b > 0.0) else 0.0


def _cubed(x):
    return x**3 + x**0


def _translated(lanes: bool) -> list[str]:
    from prescribed.export.c_types import INT_T, REAL_T, Arr, Val
    from prescribed.export.translate import Program

    program = Program("t", "t", (), lanes=lanes)
    vector = Val(Arr(1, (3,)), "x")
    program.translate_entry(_guarded, [Val(INT_T, "n"), vector], "t_guarded")
    program.translate_entry(_chained, [Val(INT_T, "k"), vector], "t_chained")
    program.translate_entry(_unguarded, [Val(REAL_T, "a"), Val(REAL_T, "b"), vector], "t_unguarded")
    program.translate_entry(_cubed, [Val(REAL_T, "x")], "t_cubed")
    return [*program.definitions, *program.helpers.values()]


def test_conditions_are_evaluated_whole_only_where_no_operand_guards_another():
    """In the lanes, ``and`` / ``or`` become ``&`` / ``|`` (no branch left for the
    vectoriser) only where evaluating every operand is the same: x[n] stays behind
    n < 3, and x[k] behind the chain k < 3 < x[k] that reads it only when k < 3."""
    guarded, chained, unguarded, cubed, *helpers = _translated(lanes=True)
    assert "&&" in guarded
    assert "&&" in chained and " & " not in chained
    assert "&&" not in unguarded and "||" not in unguarded
    assert " & " in unguarded and " | " in unguarded
    assert "pr_powi_3(" in cubed and "pr_powi_0(" in cubed
    zero = next(h for h in helpers if "pr_powi_0(" in h)
    assert "(void)x;" in zero  # no unused parameter under -Wextra -Werror


def test_the_exported_c_keeps_cs_short_circuits_and_pr_powi():
    """The branch-free forms are the lanes' only: an exported law keeps ``&&`` / ``||``
    (a flight controller may trap on a division its guard skips, or set a bool to 2)."""
    guarded, chained, unguarded, cubed, *_ = _translated(lanes=False)
    text = "\n".join([guarded, chained, unguarded])
    assert " & " not in text and " | " not in text and "||" in text and "&&" in unguarded
    assert "pr_powi(" in cubed and "pr_powi_3" not in cubed


@ps.law
@dataclass(frozen=True)
class _Terms:
    """A PD law with an integer gain: a field a sweep could vary run by run."""

    kp: float = 4.0
    terms: int = 1

    @staticmethod
    def torque(t, x, ref, p, memory, tau):
        for i in range(3):
            tau[i] = -0.01 * p.kp * p.terms * (x[i] - ref[i]) - 0.05 * x[3 + i]


def test_small_integer_fields_are_compiled_in_and_large_ones_read_whatever_the_batch(rng):
    """Each run's library depends on its own integer values only: those within
    ±SPECIALISED_RANGE are compiled in, larger ones share the library that reads them
    as columns. So a run has the same bits alone as in any batch, and agrees with the
    kernel either way."""
    from prescribed.sim.backends.lanes import SPECIALISED_RANGE, _partitions
    from prescribed.sim.simulate import stack

    sc = load_scenario(packaged_scenario("paper-ts6-accel"))
    spec = ps.MetricSpec(deadline=sc.deadline)
    terms = [1, 2, SPECIALISED_RANGE + 1, 40, 1, 300, 2, -50]
    x0 = _states(rng, len(terms))

    def batch(rows):
        return stack(
            [
                pack(
                    sc.plant,
                    _Terms(terms=terms[i]),
                    sc.reference,
                    sc.disturbance,
                    x0[i : i + 1],
                    spec,
                )
                for i in rows
            ]
        )

    whole = batch(range(len(terms)))
    groups = {c: list(rows) for c, rows in _partitions(whole)}
    assert groups == {(): [2, 3, 5, 7], (("terms", 1),): [0, 4], (("terms", 2),): [1, 6]}
    worst, _ = _compare(whole, 2.0)
    assert worst < RELATIVE
    together, _, _ = run_lanes(whole, 2000, LANES)
    for i in (0, 3, 5):
        alone, _, _ = run_lanes(batch([i]), 2000, LANES)
        np.testing.assert_array_equal(alone[0], together[i])


@ps.law(memory_size=2)
@dataclass(frozen=True)
class _Waiting:
    """Advances a clock in its memory with a helper that loops, from a while loop."""

    @staticmethod
    def torque(t, x, ref, p, memory, tau):
        while memory[0] < t:
            _advance(memory, 0.01)
        for i in range(3):
            tau[i] = -0.02 * (x[i] - ref[i]) - 0.05 * x[3 + i] + 0.0 * memory[1]


@jit
def _advance(memory, step):
    count = 0
    while count < 2:
        memory[0] += 0.5 * step
        count += 1
    memory[1] += 1.0


def test_a_loop_waiting_on_a_deferred_helper_keeps_the_helper_in_the_vector_pass():
    """Deferring ``_advance`` would leave ``while (memory[0] < t)`` spinning in the vector
    pass (the flag is raised, memory never moves): nothing is deferred then."""
    from prescribed.sim.backends.lanes import _key, _partitions
    from prescribed.sim.backends.lanes_source import lane_source

    sc = load_scenario(packaged_scenario("paper-ts6-accel"))
    batch = pack(
        sc.plant,
        _Waiting(),
        sc.reference,
        sc.disturbance,
        sc.initial[None],
        ps.MetricSpec(deadline=sc.deadline),
    )
    source = lane_source(*_key(batch, LANES, _partitions(batch)[0][0]))
    assert "#define PR_DEFERRED 0" in source
