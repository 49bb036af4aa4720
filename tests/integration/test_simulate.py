"""The simulation loop: closed-loop convergence, batch = singles, statuses, adaptive agreement."""

import numpy as np
import pytest

import prescribed as ps
from prescribed.sim.metrics import METRIC_NAMES, MetricSpec, compute_metrics

from ..conftest import PAPER_X0, paper_disturbance


@pytest.mark.parametrize("ts", [6.0, 12.0])
def test_paper_law_without_disturbance_converges_by_ts(ts):
    res = ps.simulate(plant=ps.Plant(), controller=ps.PaperPPT(ts=ts),
                      reference=ps.PAPER_REFERENCE, initial=PAPER_X0, duration=30.0)
    assert res.statuses() == [ps.Status.OK]
    k_ts = round(ts / 1e-3)
    assert np.abs(res.error[0, k_ts]).max() < 1e-3
    assert res.metrics_of(0)["error_at_ts"] < 1e-3
    # and the error really was large before: the law did the work
    assert np.abs(res.error[0, 0]).max() == pytest.approx(0.4)


def test_batch_equals_single_runs_bit_for_bit(rng):
    x0 = np.column_stack([rng.uniform(-1, 1, (8, 3)), rng.uniform(-2, 2, (8, 3))])
    kwargs = dict(plant=ps.Plant(), controller=ps.PaperPPT(ts=6.0), reference=ps.PAPER_REFERENCE,
                  duration=8.0, disturbance=paper_disturbance(ps.DisturbanceInput.ACCELERATION))
    batch = ps.simulate(initial=x0, **kwargs)
    for i in range(8):
        single = ps.simulate(initial=x0[i], **kwargs)
        for name in ("state", "reference", "torque", "metrics", "status", "rows"):
            assert np.array_equal(getattr(batch, name)[i], getattr(single, name)[0], equal_nan=True)


def test_on_the_fly_metrics_equal_metrics_of_the_recorded_trajectory():
    kwargs = dict(plant=ps.Plant(), controller=ps.PaperPPT(ts=6.0), reference=ps.PAPER_REFERENCE,
                  initial=PAPER_X0, duration=30.0,
                  disturbance=paper_disturbance(ps.DisturbanceInput.ACCELERATION))
    full = ps.simulate(**kwargs)
    none = ps.simulate(method=ps.FixedStep(record_every=0), **kwargs)
    assert none.state.shape == (1, 0, 6)
    assert np.array_equal(full.metrics, none.metrics, equal_nan=True)
    again = compute_metrics(full.time, full.error[0], full.torque[0], 1e-3,
                            MetricSpec(tol=0.01, deadline=6.0))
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
    res = ps.simulate(plant=ps.Plant(gimbal_margin=0.05), controller=ps.ZeroTorque(),
                      reference=ps.PAPER_REFERENCE, initial=[0, 1.4, 0, 0, 1.0, 0], duration=2.0)
    assert res.statuses() == [ps.Status.GIMBAL_LOCK]
    n = res.rows[0]
    assert abs(res.state[0, n - 1, 1]) > np.pi / 2 - 0.05
    assert np.all(np.abs(res.state[0, : n - 1, 1]) <= np.pi / 2 - 0.05)
    assert np.all(np.isnan(res.state[0, n:]))
    assert res.metrics_of(0)["end_time"] == pytest.approx(res.time[n - 1])


def test_non_finite_state_is_diverged():
    """η2 = 1e4 at 100 Hz: the sampled loop is violently unstable and e^(−z2) overflows."""
    res = ps.simulate(plant=ps.Plant(), controller=ps.PaperPPT(ts=5.0, eta2=1e4),
                      reference=ps.PAPER_REFERENCE, initial=PAPER_X0, duration=5.0,
                      method=ps.FixedStep(dt=0.01))
    assert res.statuses() == [ps.Status.DIVERGED]
    n = res.rows[0]
    assert n >= 1 and np.all(np.isfinite(res.state[0, :n]))


def test_sampled_loop_converges_to_the_adaptive_solution_at_first_order():
    """The held torque is an O(dt) perturbation of the continuous-time law (before ts)."""
    kwargs = dict(plant=ps.Plant(), controller=ps.PaperPPT(ts=6.0), reference=ps.PAPER_REFERENCE,
                  initial=PAPER_X0, duration=8.0,
                  disturbance=paper_disturbance(ps.DisturbanceInput.ACCELERATION))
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
        ps.simulate(plant=ps.Plant(), controller=ps.ZeroTorque(), reference=ps.PAPER_REFERENCE,
                    initial=np.zeros((1000, 6)), duration=30.0,
                    method=ps.FixedStep(max_trajectory_bytes=10**8))


def test_zero_length_run_has_one_row():
    res = ps.simulate(plant=ps.Plant(), controller=ps.Backstepping(),
                      reference=ps.PAPER_REFERENCE, initial=PAPER_X0, duration=0.0)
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
    res = ps.simulate(plant=ps.Plant(), controller=ps.PaperPPT(ts=ts), reference=ps.PAPER_REFERENCE,
                      initial=PAPER_X0, duration=8.0, method=ps.Adaptive(dt=1e-3),
                      disturbance=paper_disturbance(ps.DisturbanceInput.ACCELERATION))
    assert res.statuses() == [ps.Status.OK]
    calls = np.array(calls)
    first = calls[: np.argmax(calls >= ts)]  # the calls before the solver first reaches ts
    assert first.size > 100 and first.max() <= ts - ps.Adaptive().switch_guard
    # the second segment starts exactly at ts and never goes back before it
    assert calls[first.size] == ts and calls[first.size:].min() >= ts


def test_result_plot_delegates_to_the_plotting_functions():
    import matplotlib

    matplotlib.use("Agg")
    res = ps.simulate(plant=ps.Plant(), controller=ps.PaperPPT(ts=1.0),
                      reference=ps.PAPER_REFERENCE, initial=PAPER_X0, duration=2.0)
    fig = res.plot("torque", deadline=1.0)
    axes = fig.get_axes()
    assert len(axes) == 3
    line = axes[0].get_lines()[0]
    assert np.array_equal(line.get_ydata(), res.torque[0, :, 0])
    with pytest.raises(ValueError, match="what must be one of"):
        res.plot("bode")


def test_the_api_refuses_a_ts_beyond_the_duration_as_the_file_does():
    with pytest.raises(ValueError, match=r"controller\.ts must be ≤ duration \(10\.0\), got 50"):
        ps.simulate(plant=ps.Plant(), controller=ps.PaperPPT(ts=50.0),
                    reference=ps.PAPER_REFERENCE, initial=PAPER_X0, duration=10.0)


def test_the_api_names_what_is_wrong_with_its_input():
    kwargs = {"plant": ps.Plant(), "controller": ps.Backstepping(),
              "reference": ps.PAPER_REFERENCE, "duration": 0.01}  # fmt: skip
    with pytest.raises(ValueError, match="at least one run"):
        ps.simulate(initial=np.zeros((0, 6)), **kwargs)
    with pytest.raises(ValueError, match="complex"):
        ps.simulate(initial=np.zeros(6) + 1j, **kwargs)
    with pytest.raises(ValueError, match="inertia must have entries of at most"):
        ps.Plant(inertia=[1e308, 1e308, 1e308])
    with pytest.raises(ValueError, match="control periods"):
        ps.simulate(initial=np.zeros(6), **{**kwargs, "duration": 1e308})
    res = ps.simulate(initial=np.zeros(6), method=ps.FixedStep(dt=np.float32(1e-3) * 0 + 1e-3),
                      **kwargs)  # fmt: skip
    assert res.statuses() == [ps.Status.OK]
    assert ps.FixedStep(dt=np.float32(0.5)).dt == 0.5
