"""The simulation loop: closed-loop convergence, batch = singles, statuses, adaptive agreement."""

import numpy as np
import pytest

import prescribed as ps
from prescribed.sim.metrics import METRIC_NAMES, MetricSpec, compute_metrics

from ..conftest import PAPER_X0, paper_disturbance


@pytest.mark.parametrize("ts", [6.0, 12.0])
def test_paper_law_without_disturbance_converges_by_ts(ts):
    res = ps.simulate(
        plant=ps.Plant(),
        controller=ps.PaperPPT(ts=ts),
        reference=ps.PAPER_REFERENCE,
        initial=PAPER_X0,
        duration=30.0,
    )
    assert res.statuses() == [ps.Status.OK]
    k_ts = round(ts / 1e-3)
    assert np.abs(res.error[0, k_ts]).max() < 1e-3
    assert res.metrics_of(0)["error_at_ts"] < 1e-3
    # and the error really was large before: the law did the work
    assert np.abs(res.error[0, 0]).max() == pytest.approx(0.4)


def test_batch_equals_single_runs_bit_for_bit(rng):
    x0 = np.column_stack([rng.uniform(-1, 1, (8, 3)), rng.uniform(-2, 2, (8, 3))])
    kwargs = dict(
        plant=ps.Plant(),
        controller=ps.PaperPPT(ts=6.0),
        reference=ps.PAPER_REFERENCE,
        duration=8.0,
        disturbance=paper_disturbance(ps.DisturbanceInput.ACCELERATION),
    )
    batch = ps.simulate(initial=x0, **kwargs)
    for i in range(8):
        single = ps.simulate(initial=x0[i], **kwargs)
        for name in ("state", "reference", "torque", "metrics", "status", "rows"):
            assert np.array_equal(getattr(batch, name)[i], getattr(single, name)[0], equal_nan=True)


def test_on_the_fly_metrics_equal_metrics_of_the_recorded_trajectory():
    kwargs = dict(
        plant=ps.Plant(),
        controller=ps.PaperPPT(ts=6.0),
        reference=ps.PAPER_REFERENCE,
        initial=PAPER_X0,
        duration=30.0,
        disturbance=paper_disturbance(ps.DisturbanceInput.ACCELERATION),
    )
    full = ps.simulate(**kwargs)
    none = ps.simulate(method=ps.FixedStep(record_every=0, backend="numba"), **kwargs)
    assert none.state.shape == (1, 0, 6)
    assert np.array_equal(full.metrics, none.metrics, equal_nan=True)
    again = compute_metrics(
        full.time, full.error[0], full.torque[0], 1e-3, MetricSpec(tol=0.01, deadline=6.0)
    )
    assert np.array_equal(again, full.metrics[0], equal_nan=True)
    m = dict(zip(METRIC_NAMES, full.metrics[0], strict=True))
    assert m["peak_torque"] == np.abs(full.torque[0]).max()
    assert m["error_at_ts"] == np.abs(full.error[0, 6000]).max()
    assert m["torque_energy"] == pytest.approx((full.torque[0, :-1] ** 2).sum() * 1e-3, rel=1e-12)


def test_settling_time_definition():
    t = np.arange(11) * 0.1
    err = np.zeros((11, 3))
    err[:4, 0] = 0.5  # above tol through k = 3
    err[6, 1] = -0.02  # and once more at k = 6
    spec = MetricSpec(tol=0.01, deadline=0.5, steady_delay=0.3)
    m = dict(zip(METRIC_NAMES, compute_metrics(t, err, np.zeros((11, 3)), 0.1, spec), strict=True))
    assert m["settling_time"] == pytest.approx(0.7)
    assert m["error_at_ts"] == 0.0
    assert m["steady_error"] == 0.0  # t ≥ 0.8
    err[-1, 2] = 1.0
    m = dict(zip(METRIC_NAMES, compute_metrics(t, err, np.zeros((11, 3)), 0.1, spec), strict=True))
    assert np.isnan(m["settling_time"]) and m["steady_error"] == 1.0


def test_gimbal_lock_is_a_status_not_a_crash():
    res = ps.simulate(
        plant=ps.Plant(gimbal_margin=0.05),
        controller=ps.ZeroTorque(),
        reference=ps.PAPER_REFERENCE,
        initial=[0, 1.4, 0, 0, 1.0, 0],
        duration=2.0,
    )
    assert res.statuses() == [ps.Status.GIMBAL_LOCK]
    n = res.rows[0]
    assert abs(res.state[0, n - 1, 1]) > np.pi / 2 - 0.05
    assert np.all(np.abs(res.state[0, : n - 1, 1]) <= np.pi / 2 - 0.05)
    assert np.all(np.isnan(res.state[0, n:]))
    assert res.metrics_of(0)["end_time"] == pytest.approx(res.time[n - 1])


def test_non_finite_state_is_diverged():
    """η2 = 1e4 at 100 Hz: the sampled loop is violently unstable and e^(−z2) overflows."""
    res = ps.simulate(
        plant=ps.Plant(),
        controller=ps.PaperPPT(ts=5.0, eta2=1e4),
        reference=ps.PAPER_REFERENCE,
        initial=PAPER_X0,
        duration=5.0,
        method=ps.FixedStep(dt=0.01),
    )
    assert res.statuses() == [ps.Status.DIVERGED]
    n = res.rows[0]
    assert n >= 1 and np.all(np.isfinite(res.state[0, :n]))


def test_sampled_loop_converges_to_the_adaptive_solution_at_first_order():
    """The held torque is an O(dt) perturbation of the continuous-time law (before ts)."""
    kwargs = dict(
        plant=ps.Plant(),
        controller=ps.PaperPPT(ts=6.0),
        reference=ps.PAPER_REFERENCE,
        initial=PAPER_X0,
        duration=8.0,
        disturbance=paper_disturbance(ps.DisturbanceInput.ACCELERATION),
    )
    adaptive = ps.simulate(method=ps.Adaptive(dt=2.5e-4), **kwargs)
    assert adaptive.statuses() == [ps.Status.OK]
    assert adaptive.metrics_of(0)["error_at_ts"] < 1e-8
    errors = []
    for dt in (1e-3, 5e-4, 2.5e-4):
        fixed = ps.simulate(method=ps.FixedStep(dt=dt), **kwargs)
        stride = round(1e-3 / dt)
        coarse = fixed.state[0, ::stride][:5000]  # t < 5 s on the 1 ms grid
        errors.append(np.abs(coarse - adaptive.state[0, ::4][:5000]).max())
    ratios = np.array(errors[:-1]) / np.array(errors[1:])
    assert np.all((ratios > 1.8) & (ratios < 2.2)), ratios


def test_trajectory_storage_limit_is_a_clear_error():
    with pytest.raises(ValueError, match="raise record_every"):
        ps.simulate(
            plant=ps.Plant(),
            controller=ps.ZeroTorque(),
            reference=ps.PAPER_REFERENCE,
            initial=np.zeros((1000, 6)),
            duration=30.0,
            method=ps.FixedStep(max_trajectory_bytes=10**8),
        )


def test_zero_length_run_has_one_row():
    res = ps.simulate(
        plant=ps.Plant(),
        controller=ps.Backstepping(),
        reference=ps.PAPER_REFERENCE,
        initial=PAPER_X0,
        duration=0.0,
    )
    assert res.statuses() == [ps.Status.OK] and res.rows[0] == 1
    assert np.array_equal(res.state[0, 0], PAPER_X0)


def test_adaptive_solver_never_asks_the_pre_ts_law_for_t_at_or_after_ts(monkeypatch):
    """Instrument the right-hand side: each segment's solver stays on its side of ts."""
    import prescribed.sim.adaptive as adaptive

    calls = []
    original = adaptive.closed_loop_rhs

    def recording(t, *args):
        calls.append(t)
        return original(t, *args)

    monkeypatch.setattr(adaptive, "closed_loop_rhs", recording)
    ts = 6.0
    res = ps.simulate(
        plant=ps.Plant(),
        controller=ps.PaperPPT(ts=ts),
        reference=ps.PAPER_REFERENCE,
        initial=PAPER_X0,
        duration=8.0,
        method=ps.Adaptive(dt=1e-3),
        disturbance=paper_disturbance(ps.DisturbanceInput.ACCELERATION),
    )
    assert res.statuses() == [ps.Status.OK]
    calls = np.array(calls)
    first = calls[: np.argmax(calls >= ts)]  # the calls before the solver first reaches ts
    assert first.size > 100 and first.max() <= ts - ps.Adaptive().switch_guard
    # the second segment starts exactly at ts and never goes back before it
    assert calls[first.size] == ts and calls[first.size :].min() >= ts


def _peak_time_spy(monkeypatch):
    """Record the time of the peak that :func:`peak_torque` reports."""
    import prescribed.sim.adaptive as adaptive

    seen = []
    original = adaptive.peak_torque

    def spy(*args):
        peaks, t_peak = original(*args)
        seen.append(t_peak)
        return peaks, t_peak

    monkeypatch.setattr(adaptive, "peak_torque", spy)
    return seen


def test_adaptive_peak_torque_of_a_smooth_law_reads_between_the_grid_points(monkeypatch):
    """Bounded, smooth torque: the solver's steps refine a coarse grid's peak, never exceed
    the true one, and the other metrics stay those of the grid."""
    x0 = np.array([0.0, 0.3, 0.0, 0.3, 0.0, 0.0])  # on Θd(0), Θ̇d(0): the peak is mid-run
    kwargs = dict(
        plant=ps.Plant(),
        controller=ps.Backstepping(),
        reference=ps.PAPER_REFERENCE,
        initial=x0,
        duration=6.5,
        disturbance=paper_disturbance(ps.DisturbanceInput.ACCELERATION),
    )
    seen = _peak_time_spy(monkeypatch)
    coarse = ps.simulate(method=ps.Adaptive(dt=0.25), **kwargs)
    true = np.abs(ps.simulate(method=ps.Adaptive(dt=1e-4), **kwargs).torque[0]).max()
    m = dict(zip(METRIC_NAMES, coarse.metrics[0], strict=True))
    grid = np.abs(coarse.torque[0]).max(axis=0)
    assert 0.0 < seen[0] < 6.5 and seen[0] % 0.25 != 0.0  # a solver step, not a grid point
    assert grid.max() < m["peak_torque"] <= true * (1 + 1e-9)
    assert m["peak_torque"] == pytest.approx(true, rel=1e-3)
    axes = np.array([m[f"peak_torque_{i}"] for i in (1, 2, 3)])
    assert np.all(axes >= grid) and m["peak_torque"] == axes.max()
    on_grid = dict(
        zip(
            METRIC_NAMES,
            compute_metrics(
                coarse.time, coarse.error[0], coarse.torque[0], 0.25, MetricSpec(tol=0.01)
            ),
            strict=True,
        )
    )
    for name in set(METRIC_NAMES) - {
        "peak_torque",
        "peak_torque_1",
        "peak_torque_2",
        "peak_torque_3",
    }:
        assert m[name] == on_grid[name] or (np.isnan(m[name]) and np.isnan(on_grid[name]))


def test_adaptive_peak_torque_of_the_printed_law_grows_without_bound_towards_ts(monkeypatch):
    """d as torque: |τ| of eqs. (17), (21) grows like (ts − t)^(η1 − 2) as t → ts, so the
    peak is at the solver's last step, ts − guard, far above the 1 ms grid's."""
    law = ps.PaperPPT(ts=6.0)
    kwargs = dict(
        plant=ps.Plant(),
        controller=law,
        reference=ps.PAPER_REFERENCE,
        initial=PAPER_X0,
        duration=6.5,
        disturbance=paper_disturbance(),
    )
    seen = _peak_time_spy(monkeypatch)
    peaks = {}
    for guard in (1e-6, 1e-8, ps.Adaptive().switch_guard):
        res = ps.simulate(
            method=ps.Adaptive(dt=1e-3, rtol=1e-6, atol=1e-8, switch_guard=guard), **kwargs
        )
        assert res.statuses() == [ps.Status.OK]
        assert seen[-1] == pytest.approx(law.ts - guard, abs=guard * 1e-3)
        peaks[guard] = res.metrics_of(0)["peak_torque"]
    grid = np.abs(res.torque[0]).max()
    assert peaks[ps.Adaptive().switch_guard] >= 10 * grid
    assert peaks[1e-8] > peaks[1e-6]
    assert peaks[1e-8] / peaks[1e-6] == pytest.approx(100 ** (2 - law.eta1), rel=0.1)
    # the tolerances only move the state at ts − guard, not the singularity
    tight = ps.simulate(method=ps.Adaptive(dt=1e-3, switch_guard=1e-6), **kwargs)
    assert tight.metrics_of(0)["peak_torque"] == pytest.approx(peaks[1e-6], rel=1e-3)


def test_peak_torque_merges_grid_and_steps_and_skips_non_finite_steps():
    from prescribed.sim.adaptive import peak_torque

    time = np.array([0.0, 1.0, 2.0])
    grid = np.array([[1.0, -2.0, 0.0], [0.0, 3.0, 0.0], [0.0, 0.0, -1.0]])
    steps_t = np.array([0.5, 1.5, 1.7])
    steps = np.array([[-4.0, 0.0, 0.0], [np.nan, 9.0, 0.0], [0.0, 0.0, np.inf]])
    peaks, t_peak = peak_torque(time, grid, steps_t, steps)
    assert np.array_equal(peaks, [4.0, 3.0, 1.0]) and t_peak == 0.5
    peaks, t_peak = peak_torque(time, grid, steps_t[1:], steps[1:])  # the grid alone
    assert np.array_equal(peaks, [1.0, 3.0, 1.0]) and t_peak == 1.0


def test_result_plot_delegates_to_the_plotting_functions():
    import matplotlib

    matplotlib.use("Agg")
    res = ps.simulate(
        plant=ps.Plant(),
        controller=ps.PaperPPT(ts=1.0),
        reference=ps.PAPER_REFERENCE,
        initial=PAPER_X0,
        duration=2.0,
    )
    fig = res.plot("torque", deadline=1.0)
    axes = fig.get_axes()
    assert len(axes) == 3
    line = axes[0].get_lines()[0]
    assert np.array_equal(line.get_ydata(), res.torque[0, :, 0])
    with pytest.raises(ValueError, match="what must be one of"):
        res.plot("bode")


def test_the_api_refuses_a_ts_beyond_the_duration_as_the_file_does():
    with pytest.raises(ValueError, match=r"controller\.ts must be ≤ duration \(10\.0\), got 50"):
        ps.simulate(
            plant=ps.Plant(),
            controller=ps.PaperPPT(ts=50.0),
            reference=ps.PAPER_REFERENCE,
            initial=PAPER_X0,
            duration=10.0,
        )


def test_the_api_names_what_is_wrong_with_its_input():
    kwargs = {
        "plant": ps.Plant(),
        "controller": ps.Backstepping(),
        "reference": ps.PAPER_REFERENCE,
        "duration": 0.01,
    }
    with pytest.raises(ValueError, match="at least one run"):
        ps.simulate(initial=np.zeros((0, 6)), **kwargs)
    with pytest.raises(ValueError, match="complex"):
        ps.simulate(initial=np.zeros(6) + 1j, **kwargs)
    with pytest.raises(ValueError, match="inertia must have entries of at most"):
        ps.Plant(inertia=[1e308, 1e308, 1e308])
    with pytest.raises(ValueError, match="control periods"):
        ps.simulate(initial=np.zeros(6), **{**kwargs, "duration": 1e308})
    res = ps.simulate(
        initial=np.zeros(6), method=ps.FixedStep(dt=np.float32(1e-3) * 0 + 1e-3), **kwargs
    )
    assert res.statuses() == [ps.Status.OK]
    assert ps.FixedStep(dt=np.float32(0.5)).dt == 0.5
