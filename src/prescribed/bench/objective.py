"""The tuning objective: a generation of candidate laws flown on a suite's tracks, scored.

Seeds. The bench scores a law on runs 0 … runs − 1 of each track's sweep (run j's
initial state and draws from ``SeedSequence(root, spawn_key=(j,))``, its sensor noise and
random disturbance from stream j of their own seeds). A tuning flies runs
:data:`TUNING_FIRST_RUN` … :data:`TUNING_FIRST_RUN` + R − 1 of the same sweeps: the same
root, other spawn keys and noise streams. A bench has at most
:data:`~prescribed.study.sweep.MAX_RUNS` runs, so no run index, hence no seed, is in
both sets: the law is never tuned on the states it is scored on. Every candidate flies
the same tuning runs (common random numbers), so candidates differ by their parameters
only.

Score (minimised). Over the runs of all chosen tracks pooled, with e = max|z1| after the
deadline (rad) of a run ending ``ok`` and +∞ for any other end: E = p95 of e (a sample,
inverted CDF); T = p95 of the peak torque of the ``ok`` runs (N·m); s = the success rate
(``ok`` and max|z1| at the deadline ≤ tol). The constraints are T ≤ the limit and
s ≥ :data:`MIN_SUCCESS`; their violation is v = max(0, log10(T/limit)) (the torque's
excess in decades) + max(0, MIN_SUCCESS − s)/(1 − MIN_SUCCESS) (the success deficit in
percentage points, which dominates: a run that fails weighs more than torque, and T is
read over the ``ok`` runs only) + max(0, log10(min(A, 1e3)/tol)), A the p95 of max|z1|
at the deadline (+∞ for a run not ``ok``), whose term leads a law that misses tol in
every run towards it (:data:`NO_RUN_VIOLATION` when no run ended ``ok``, or the candidate's
parameters are refused). The objective is log10(clip(E, 1e-15, 1e3)) when
v = 0, and 3 + v otherwise: every feasible candidate ranks before every infeasible one,
and those rank by how far they are from feasible.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from ..control.registry import law_class
from ..errors import ScenarioError
from ..sim.simulate import run_packed, stack
from ..study.sweep import MAX_RUNS, prepare_chunk
from .suite import Suite

#: The first run index of the tuning seed set (every bench run index is below it).
TUNING_FIRST_RUN = MAX_RUNS
#: The success rate a tuned law must keep.
MIN_SUCCESS = 0.99
#: Default limit on the p95 peak torque (N·m): the yaw limit of the default rotors, the
#: smallest torque every axis can give (see :mod:`prescribed.control.cascade_pid`).
DEFAULT_PEAK_TORQUE = 1.28
#: The violation of a candidate with no ``ok`` run.
NO_RUN_VIOLATION = 200.0
_LOG_ERROR_RANGE = (-15.0, 3.0)


def tuning_sweep(suite: Suite, track, kind: str, parameters: dict, runs: int):
    """The sweep of ``track`` flown by ``kind`` with ``parameters`` set, whose runs
    TUNING_FIRST_RUN … TUNING_FIRST_RUN + ``runs`` − 1 are the tuning runs."""
    fields = {f.name for f in dataclasses.fields(law_class(kind, suite.folders))}
    sweep = suite.sweep(track, kind, fields, parameters)
    return dataclasses.replace(sweep, runs=TUNING_FIRST_RUN + runs)


def _group_key(group) -> tuple:
    """What the groups of different candidates share to fly as one batch: the compiled
    blocks, the step, the duration and the plant."""
    method = group.method
    return (
        *map(id, group.batch.blocks),
        method.dt,
        method.substeps,
        method.tableau.name,
        group.duration,
        group.batch.quaternion_plant,
    )


def _prepare(sweep, runs: int):
    """:func:`prepare_chunk` of the tuning runs; every run ``invalid`` with the message when
    the candidate's own controller table is refused."""
    from ..study.columns import PreparedChunk

    start, stop = TUNING_FIRST_RUN, TUNING_FIRST_RUN + runs
    try:
        sweep.base_deadline()  # the candidate's table, parsed once
        return prepare_chunk(sweep, start, stop)
    except ScenarioError as exc:
        columns = {
            "run": np.arange(start, stop, dtype=np.int64),
            "status": np.full(runs, "invalid", dtype=object),
            "message": np.full(runs, str(exc), dtype=object),
        }
        return PreparedChunk(
            start,
            stop,
            columns,
            np.zeros(runs, dtype=bool),
            (),
            sweep.backend,
            ("run", "status", "message"),
        )


def fly(sweeps, runs: int) -> list:
    """The tuning runs of every sweep in ``sweeps`` (one per candidate, one track), those that
    share a compiled law and step flown as one batch; a DataFrame of rows per sweep."""
    from ..study.columns import table

    prepared = [_prepare(s, runs) for s in sweeps]
    batches: dict[tuple, list] = {}
    for candidate, chunk in enumerate(prepared):
        for group in chunk.groups:
            batches.setdefault(_group_key(group), []).append((candidate, group))
    outcomes: list[list] = [[] for _ in prepared]
    for parts in batches.values():
        group = parts[0][1]
        method = dataclasses.replace(group.method, backend=sweeps[0].backend)
        result = run_packed(stack([g.batch for _, g in parts]), group.duration, method)
        k = 0
        for candidate, g in parts:
            outcomes[candidate].append((g, _rows(result, k, k + g.batch.runs)))
            k += g.batch.runs
    return [table(chunk, found) for chunk, found in zip(prepared, outcomes, strict=True)]


def _rows(result, start: int, stop: int):
    """Rows [start, stop) of a batch's result: their status, metrics and messages."""
    messages = {k - start: text for k, text in result.messages.items() if start <= k < stop}
    return _Outcome(result.status[start:stop], result.metrics[start:stop], messages)


@dataclasses.dataclass(frozen=True)
class _Outcome:
    """What :func:`prescribed.study.columns.table` reads of a result."""

    status: np.ndarray
    metrics: np.ndarray
    messages: dict


def score(frames, tol: float, limit: float) -> dict:
    """The figures and objective of one candidate from its rows on every track (see the
    module docstring)."""
    import pandas as pd

    frame = pd.concat(frames, ignore_index=True)
    status = frame["status"].astype(str).to_numpy()
    ok = status == "ok"
    tested = status != "invalid"
    after = frame["error_after_ts"].to_numpy(dtype=float)
    at = frame["error_at_ts"].to_numpy(dtype=float)
    penalised = np.where(ok, np.nan_to_num(after, nan=np.inf), np.inf)[tested]
    error = float(np.percentile(penalised, 95, method="inverted_cdf")) if tested.any() else None
    peaks = frame["peak_torque"].to_numpy(dtype=float)[ok]
    torque = float(np.percentile(peaks, 95)) if peaks.size else None
    success = float((ok & (at <= tol)).sum() / tested.sum()) if tested.any() else 0.0
    if torque is None:
        violation = NO_RUN_VIOLATION
    else:  # the last term leads a law that misses tol everywhere towards it
        at_p95 = float(np.percentile(np.where(ok, at, np.inf)[tested], 95, method="inverted_cdf"))
        violation = max(0.0, math.log10(max(torque, 1e-300) / limit))
        violation += max(0.0, MIN_SUCCESS - success) / (1.0 - MIN_SUCCESS)
        violation += max(0.0, math.log10(min(at_p95, 1e3) / tol))
    low, high = _LOG_ERROR_RANGE
    shown = math.inf if error is None else error
    objective = (
        min(max(math.log10(max(shown, 1e-300)), low), high) if violation == 0 else high + violation
    )
    messages = [
        m
        for m, s in zip(frame.get("message", [""] * len(frame)), status, strict=True)
        if s == "invalid" and m
    ]
    return {
        "objective": float(objective),
        "error_after_deadline_p95": shown,
        "peak_torque_p95": math.nan if torque is None else torque,
        "success_rate": success,
        "violation": float(violation),
        "feasible": violation == 0,
        "invalid_runs": int((~tested).sum()),
        "message": messages[0] if messages else "",
    }


def evaluate(suite: Suite, kind: str, candidates: list[dict], runs: int, limit: float) -> list:
    """The :func:`score` of each candidate (its parameters by field) on every track of
    ``suite``: per track, every candidate's tuning runs in one batch."""
    per_candidate: list[list] = [[] for _ in candidates]
    for track in suite.tracks:
        sweeps = [tuning_sweep(suite, track, kind, c, runs) for c in candidates]
        for frames, frame in zip(per_candidate, fly(sweeps, runs), strict=True):
            frames.append(frame)
    return [score(frames, suite.tol, limit) for frames in per_candidate]
