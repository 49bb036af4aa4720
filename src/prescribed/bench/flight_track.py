"""A flight track's figures: how a law flies as the inner loop of a position loop.

A flight track's rows are a flight sweep's (:mod:`prescribed.study.flight_chunks`): one
row per run, its status and :data:`prescribed.sim.flight.METRICS`. A run succeeds when
it ends ``ok`` (not ``crashed``, ``flyaway``, ``diverged`` or ``law_error``) and its
position RMSE over the flight, √(mean_k ‖p_k − r_d(t_k)‖²), is ≤ the track's
``position_tol`` (m). On the track's Pareto plane a law sits at (accuracy, effort) =
(p95 of the position RMSE over the valid runs, a run not ending ``ok`` counted as
infinite, m; p95 of the peak torque max_i |τ_i| over the ``ok`` runs, N·m).
"""

from __future__ import annotations

import numpy as np

from ..study.certificate import failure_upper_bound
from ..study.flight_summary import SUMMARISED, summarise
from ..study.quantiles import percentiles, status_counts

#: The Pareto plane of a flight track, as the leaderboard states it.
FLIGHT_PARETO = {
    "x": "accuracy: p95 of the position RMSE (m), a run not ok = inf",
    "y": "effort: p95 of peak |tau| over the ok runs (N·m)",
}
#: Per-axis torque peaks of a flight's metrics (N·m).
TORQUE_PEAKS = ("torque_peak_x", "torque_peak_y", "torque_peak_z")


def summarise_flight_track(frame, sweep, position_tol: float, deadline: float) -> dict:
    """The figures of one law on one flight track, from its rows.

    Parameters
    ----------
    frame : pandas.DataFrame
        The track's rows (``run``, ``cell``, ``status`` and the flight metrics).
    sweep : prescribed.study.sweep.Sweep
        The track's flight sweep (one cell).
    position_tol : float
        Success tolerance on the position RMSE, m.
    deadline : float
        The law's ts (s; the suite's deadline for a law without one), recorded.

    Returns
    -------
    dict
        ``kind = "flight"``; run counts and statuses; success (see the module
        docstring), its rate and one-sided Clopper-Pearson 95 % lower bound; the p50,
        p95 and max over the ``ok`` runs of the flight sweep's summarised metrics
        (:data:`~prescribed.study.flight_summary.SUMMARISED`: position RMSE and maximum
        error, m; attitude RMSE, rad; saturated time, s), computed by its own summary,
        and of the final position error (m), maximum attitude error (rad), peak torque
        (N·m), peak thrust (N) and rotor energy (J); ``saturated_runs``, the ``ok`` runs
        that touched a rotor limit; ``accuracy`` and ``effort``, the Pareto plane.
    """

    status = frame["status"].astype(str)
    ok = (status == "ok").to_numpy()
    invalid = int((status == "invalid").sum())
    valid = len(frame) - invalid
    rmse = frame["position_rmse"].to_numpy(dtype=float)
    success = int((ok & (rmse <= position_tol)).sum())
    bound = failure_upper_bound(valid - success, valid) if valid else None
    penalised = np.where(ok, rmse, np.inf)[(status != "invalid").to_numpy()]
    accuracy = (
        float(np.percentile(penalised, 95, method="inverted_cdf")) if penalised.size else None
    )
    torque = frame[list(TORQUE_PEAKS)].to_numpy(dtype=float).max(axis=1)[ok]
    cell = summarise(frame, sweep)[0]  # the flight sweep's own summary of the rows
    return {
        "kind": "flight",
        "runs": len(frame),
        "valid": valid,
        "invalid": invalid,
        "statuses": status_counts(status),
        "success": success,
        "success_rate": success / valid if valid else None,
        "success_lower_bound_95": None if bound is None else 1.0 - bound,
        "deadline": deadline,
        "position_tol": position_tol,
        **{name: cell[name] for name in SUMMARISED},
        "final_position_error": percentiles(frame["final_position_error"].to_numpy(float)[ok]),
        "attitude_max_error": percentiles(frame["attitude_max_error"].to_numpy(float)[ok]),
        "peak_torque": percentiles(torque),
        "thrust_peak": percentiles(frame["thrust_peak"].to_numpy(float)[ok]),
        "energy": percentiles(frame["energy"].to_numpy(float)[ok]),
        "saturated_runs": int((frame["saturation_time"].to_numpy(float)[ok] > 0).sum()),
        "accuracy": None if accuracy is None or not np.isfinite(accuracy) else accuracy,
        "effort": float(np.percentile(torque, 95)) if torque.size else None,
    }


__all__ = ["FLIGHT_PARETO", "TORQUE_PEAKS", "summarise_flight_track"]
