"""What every bench track reports of its claim: run counts, success and its bound, and the
point (accuracy, effort) of the track's Pareto plane."""

from __future__ import annotations

import numpy as np

from ..study.certificate import failure_upper_bound
from ..study.quantiles import status_counts


def track_claim(frame, error, tol: float, peaks) -> tuple[np.ndarray, dict, dict]:
    """``(ok, counts, plane)`` of a track's rows.

    Parameters
    ----------
    frame : pandas.DataFrame
        The track's rows, with their ``status``.
    error : numpy.ndarray, shape (runs,)
        The figure the claim bounds (rad at the deadline, or m of position RMSE).
    tol : float
        The claim's bound on ``error``; a run succeeds when it ends ``ok`` within it.
    peaks : numpy.ndarray, shape (runs,)
        Each run's peak torque, N·m.

    Returns
    -------
    ok : numpy.ndarray of bool, shape (runs,)
        The runs that ended ``ok``.
    counts : dict
        ``runs``, ``valid`` (runs whose sampled scenario was valid), ``invalid``,
        ``statuses``, ``success``, ``success_rate`` and ``success_lower_bound_95``
        (one-sided Clopper-Pearson, 1 − :func:`~prescribed.study.certificate.failure_upper_bound`).
    plane : dict
        ``accuracy``: the 95th percentile (a sample, inverted CDF) of ``error`` over the
        valid runs, a run not ``ok`` counted as infinite (None when infinite);
        ``effort``: the 95th percentile of ``peaks`` over the ``ok`` runs.
    """
    status = frame["status"].astype(str)
    ok = (status == "ok").to_numpy()
    invalid = int((status == "invalid").sum())
    valid = len(frame) - invalid
    success = int((ok & (error <= tol)).sum())
    bound = failure_upper_bound(valid - success, valid) if valid else None
    # a sample, not an interpolation (which ∞ beside ∞ would make NaN)
    penalised = np.where(ok, error, np.inf)[(status != "invalid").to_numpy()]
    accuracy = (
        float(np.percentile(penalised, 95, method="inverted_cdf")) if penalised.size else None
    )
    counts = {
        "runs": len(frame),
        "valid": valid,
        "invalid": invalid,
        "statuses": status_counts(status),
        "success": success,
        "success_rate": success / valid if valid else None,
        "success_lower_bound_95": None if bound is None else 1.0 - bound,
    }
    plane = {
        "accuracy": None if accuracy is None or not np.isfinite(accuracy) else accuracy,
        "effort": float(np.percentile(peaks[ok], 95)) if ok.any() else None,
    }
    return ok, counts, plane


__all__ = ["track_claim"]
