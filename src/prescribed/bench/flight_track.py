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

from ..study.flight_summary import SUMMARISED, summarise
from ..study.quantiles import percentiles
from .claims import track_claim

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

    rmse = frame["position_rmse"].to_numpy(dtype=float)
    peaks = frame[list(TORQUE_PEAKS)].to_numpy(dtype=float).max(axis=1)
    ok, counts, plane = track_claim(frame, rmse, position_tol, peaks)
    torque = peaks[ok]
    cell = summarise(frame, sweep)[0]  # the flight sweep's own summary of the rows
    return {
        "kind": "flight",
        **counts,
        "deadline": deadline,
        "position_tol": position_tol,
        **{name: cell[name] for name in SUMMARISED},
        "final_position_error": percentiles(frame["final_position_error"].to_numpy(float)[ok]),
        "attitude_max_error": percentiles(frame["attitude_max_error"].to_numpy(float)[ok]),
        "peak_torque": percentiles(torque),
        "thrust_peak": percentiles(frame["thrust_peak"].to_numpy(float)[ok]),
        "energy": percentiles(frame["energy"].to_numpy(float)[ok]),
        "saturated_runs": int((frame["saturation_time"].to_numpy(float)[ok] > 0).sum()),
        **plane,
    }


__all__ = ["FLIGHT_PARETO", "TORQUE_PEAKS", "summarise_flight_track"]
