"""Percentiles (certificate, flight summary, bench) and the bench's status counts."""

from __future__ import annotations

import numpy as np


def percentiles(values, qs=(50, 95)) -> dict:
    """``{"p50": …, "p95": …, "max": …}`` (one ``pQ`` per ``qs``) of the finite ``values``.

    Parameters
    ----------
    values : array_like
        The figures, any shape (flattened); NaN and ±inf are left out.
    qs : sequence of int
        The percentiles, in percent.

    Returns
    -------
    dict
        Floats, or None each when no value is finite.
    """
    v = np.asarray(values, dtype=float).reshape(-1)
    v = v[np.isfinite(v)]
    if v.size == 0:
        return {**{f"p{q}": None for q in qs}, "max": None}
    return {**{f"p{q}": float(np.percentile(v, q)) for q in qs}, "max": float(v.max())}


def status_counts(status) -> dict:
    """{label: runs} of every status (zeros included, in the order of the enum), then any
    other label found, from a pandas Series of status labels."""
    from ..sim.result import Status

    counts = {str(k): int(v) for k, v in status.value_counts().items()}
    out = {s.label: counts.pop(s.label, 0) for s in Status}
    return {**out, **dict(sorted(counts.items()))}


__all__ = ["percentiles", "status_counts"]
