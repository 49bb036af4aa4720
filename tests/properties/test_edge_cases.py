"""Numerical edge cases: the switch at ts on and between control instants, tiny runs, rest."""

import numpy as np
import pytest

import prescribed as ps
from prescribed.testing import evaluate

from ..conftest import PAPER_X0


@pytest.mark.parametrize("after_ts", list(ps.AfterTs))
def test_zero_error_at_a_reference_at_rest_gives_zero_torque(rng, after_ts):
    law = ps.PaperPPT(
        ts=6.0,
        after_ts=after_ts,
        inertia=[[0.05, 0.004, -0.002], [0.004, 0.04, 0.001], [-0.002, 0.001, 0.07]],
    )
    for _ in range(20):
        attitude = rng.uniform([-1, -1.2, -3], [1, 1.2, 3])
        ref = np.concatenate([attitude, np.zeros(6)])
        x = np.concatenate([attitude, np.zeros(3)])
        tau = np.empty(3)
        for t in (0.0, 3.0, 5.999, 6.0, 20.0):
            tau[:] = evaluate(law, t, x, ref)
            assert np.all(tau == 0.0)


def _run(ts, dt, duration):
    return ps.simulate(
        plant=ps.Plant(),
        controller=ps.PaperPPT(ts=ts),
        reference=ps.PAPER_REFERENCE,
        initial=PAPER_X0,
        duration=duration,
        method=ps.FixedStep(dt=dt),
    )


def test_ts_on_a_control_instant_switches_at_that_instant():
    """ts = 6 is instant k = 6000; the after-ts law (finite gains) applies from there."""
    res = _run(6.0, 1e-3, 6.01)
    k = 6000
    assert res.time[k] == 6.0
    tau = np.empty(3)
    ref = np.concatenate(ps.PAPER_REFERENCE(6.0))
    tau[:] = evaluate(ps.PaperPPT(ts=6.0), 6.0, res.state[0, k], ref)
    assert np.array_equal(tau, res.torque[0, k])
    assert res.metrics_of(0)["error_at_ts"] == np.abs(res.error[0, k]).max()


def test_ts_between_control_instants_uses_the_next_instant():
    res = _run(6.0005, 1e-3, 7.0)
    assert res.statuses() == [ps.Status.OK]
    # the last pre-ts instant is 6.000, 0.5 ms before ts: gain η2/(ts − t) = 4640 1/s
    assert res.metrics_of(0)["error_at_ts"] == np.abs(res.error[0, 6001]).max()
    assert np.all(np.isfinite(res.torque[0]))


def test_one_step_run():
    res = ps.simulate(
        plant=ps.Plant(),
        controller=ps.Backstepping(),
        reference=ps.PAPER_REFERENCE,
        initial=PAPER_X0,
        duration=1e-3,
    )
    assert res.statuses() == [ps.Status.OK] and res.rows[0] == 2
    assert not np.array_equal(res.state[0, 1], res.state[0, 0])
    m = res.metrics_of(0)
    assert m["torque_energy"] == pytest.approx((res.torque[0, 0] ** 2).sum() * 1e-3, rel=1e-12)
