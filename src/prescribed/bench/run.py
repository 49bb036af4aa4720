"""Running a suite for each law: per law and track ``runs.parquet``, a scorecard per law.

``DIR/<law>/<track>/runs.parquet`` holds one row per run (status and every metric of
:data:`prescribed.sim.metrics.METRIC_NAMES`, or of :data:`prescribed.sim.flight.METRICS`
on a flight track: the flight sweep's rows, :mod:`.flight_track`), and ``track.json``
beside it the track's summary with the fingerprint and provenance of its sweep. Both
are written atomically, the table first, so an interrupted bench leaves only finished
pairs; run again into the same folder, it skips every pair whose ``track.json``
records the same fingerprint (the documents, seeds, runs and
:func:`prescribed.provenance.provenance`) and whose table holds exactly its runs, and
computes the others from scratch.
``DIR/<law>/card.json`` is the scorecard: every track's summary with what it was made
from (suite, package version, law parameters and source hash, seeds, backend, CPU).
"""

from __future__ import annotations

import dataclasses
import enum
import io
import json
import os
import platform
import re
from pathlib import Path

import numpy as np

from ..control.registry import law_class
from ..output.files import atomic_write_bytes, atomic_write_text
from ..provenance import closure_digest, package_version
from ..study.quantiles import percentiles
from ..study.sweep import chunk_bounds, run_chunk
from .claims import track_claim
from .flight_track import summarise_flight_track
from .suite import Suite, suite_from_document

CARD_VERSION = 1
#: Runs simulated per call (a chunk; it does not change the rows).
CHUNK = 100
#: Relative and absolute tolerance of :func:`check_card` on each figure.
CHECK_RTOL, CHECK_ATOL = 1e-9, 1e-12


def folder_name(law: str) -> str:
    """``law`` with every character outside [A-Za-z0-9_.+-] written ``_``."""
    return re.sub(r"[^A-Za-z0-9_.+-]", "_", law)


def summarise_track(frame, tol: float, deadline: float) -> dict:
    """The figures of one law on one track, from its rows.

    A run succeeds when its status is ``ok`` and max|z1| at the deadline is ≤ ``tol``.
    Runs whose sampled scenario is invalid did not test the law and are left out of
    n. The bound is the one-sided Clopper-Pearson 95 % lower bound on the success
    probability, 1 − :func:`~prescribed.study.certificate.failure_upper_bound`.
    Percentiles are over the ``ok`` runs; ``accuracy`` (the Pareto front's x) is the
    95th percentile (inverted CDF) of the error at the deadline over all valid runs with a run that
    did not end ``ok`` counted as infinite (None), and ``effort`` (its y) the 95th
    percentile of the peak torque of the ``ok`` runs. ``torque_variation`` is
    ∫|τ̇| dt = chattering × end_time (N·m).
    """
    error = frame["error_at_ts"].to_numpy(dtype=float)
    torque = frame["peak_torque"].to_numpy(dtype=float)
    ok, counts, plane = track_claim(frame, error, tol, torque)
    peaks = torque[ok]
    variation = (frame["chattering"] * frame["end_time"]).to_numpy(dtype=float)
    settling = frame["settling_time"].to_numpy(dtype=float)[ok]
    return {
        **counts,
        "deadline": deadline,
        "tol": tol,
        "error_at_deadline": percentiles(error[ok]),
        "error_after_deadline": percentiles(frame["error_after_ts"].to_numpy(float)[ok]),
        "settling_time": percentiles(settling),
        "never_settled": int(ok.sum() - np.isfinite(settling).sum()),
        "peak_torque": percentiles(peaks),
        "torque_energy": percentiles(frame["torque_energy"].to_numpy(float)[ok]),
        "torque_variation": percentiles(variation[ok]),
        "saturation_time": percentiles(frame["saturation_time"].to_numpy(float)[ok]),
        **plane,
    }


def _parquet_bytes(frame) -> bytes:
    buffer = io.BytesIO()
    frame.to_parquet(buffer, index=False)
    return buffer.getvalue()


def run_track(sweep, progress=True, label="track"):
    """Every run of ``sweep`` as one DataFrame in run order, with a progress bar."""
    import pandas as pd
    from tqdm import tqdm

    bar = tqdm(
        total=sweep.total, unit="run", desc=label, smoothing=0.1, disable=None if progress else True
    )
    frames = []
    try:
        for start, stop in chunk_bounds(sweep.total, CHUNK):
            frames.append(run_chunk(sweep, start, stop))
            bar.update(stop - start)
    finally:
        bar.close()
    return pd.concat(frames, ignore_index=True)


def _finished(folder: Path, fingerprint: str, total: int) -> dict | None:
    """The summary of a finished pair in ``folder`` made by the same sweep, else None."""
    import pandas as pd

    try:
        record = json.loads((folder / "track.json").read_text(encoding="utf-8"))
        if record.get("fingerprint") != fingerprint or not isinstance(record["summary"], dict):
            return None
        rows = pd.read_parquet(folder / "runs.parquet", columns=["run"])["run"].to_numpy()
    except Exception:  # missing, damaged or another sweep's: computed again
        return None
    if not np.array_equal(rows, np.arange(total)):
        return None
    return record["summary"]


def _plain(value):
    """A law field's value as JSON (lists for arrays, names for enums, repr otherwise)."""
    if isinstance(value, enum.Enum):
        return _plain(value.value)
    if isinstance(value, bool | int | str) or value is None:
        return value
    if isinstance(value, float):
        return value if np.isfinite(value) else repr(value)
    if isinstance(value, np.ndarray | np.generic | list | tuple):
        return np.asarray(value).tolist()
    if dataclasses.is_dataclass(value):
        return {f.name: _plain(getattr(value, f.name)) for f in dataclasses.fields(value)}
    return repr(value)


def law_parameters(law) -> dict:
    """The fields of a built law instance, JSON-safe."""
    return {f.name: _plain(getattr(law, f.name)) for f in dataclasses.fields(law)}


def cpu() -> dict:
    """The CPU the bench ran on: model name, cores, and its SIMD flags of interest."""
    model, flags = platform.processor() or platform.machine(), set()
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            key, _, value = line.partition(":")
            if key.strip() == "model name":
                model = value.strip()
            elif key.strip() == "flags":
                flags = set(value.split())
                break
    except OSError:
        pass
    simd = [f for f in ("sse4_2", "avx", "avx2", "fma", "avx512f") if f in flags]
    return {"model": model, "cores": os.cpu_count(), "simd": simd}


def bench_law(suite: Suite, law: str, out, progress=True, tracks=None, tuning=None) -> dict:
    """Run every track of ``suite`` (or those named in ``tracks``) for ``law``; write the
    runs, the summaries and ``card.json`` under ``out/<law>/``; return the card.

    ``tuning``, from a tuned bench, is recorded in the card: ``{"budget": N, "parameters":
    {field: value} or None (the law has no tunable field: its defaults), ...}``; the
    parameters given are the law's. Pairs already finished in ``out`` by the same sweep
    are read back, not run again.
    """
    out = Path(out)
    cls = law_class(law, suite.folders)
    fields = {f.name for f in dataclasses.fields(cls)}
    law_folder = out / folder_name(law)
    summaries, provenance, parameters, reused = {}, None, None, []
    for track in suite.tracks:
        if tracks is not None and track.name not in tracks:
            continue
        sweep = suite.sweep(track, law, fields, (tuning or {}).get("parameters"))
        folder = law_folder / track.name
        fingerprint = sweep.fingerprint()
        if parameters is None:
            parameters = law_parameters(sweep.parse(sweep.document(0)[0]).controller)
            provenance = sweep.provenance()
        summary = _finished(folder, fingerprint, sweep.total)
        if summary is None:
            frame = run_track(sweep, progress, label=f"{law} {track.name}")
            if track.flight:
                summary = summarise_flight_track(
                    frame, sweep, track.position_tol, sweep.base_deadline()
                )
            else:
                summary = summarise_track(frame, suite.tol, sweep.base_deadline())
            folder.mkdir(parents=True, exist_ok=True)
            atomic_write_bytes(folder / "runs.parquet", _parquet_bytes(frame))
            record = {
                "law": law,
                "track": track.name,
                "fingerprint": fingerprint,
                "provenance": sweep.provenance(),
                "summary": summary,
            }
            atomic_write_text(folder / "track.json", json.dumps(record, indent=2) + "\n")
        else:
            reused.append(track.name)
        summaries[track.name] = summary
    flights = any(t.flight for t in suite.tracks)
    card = {
        "card_version": CARD_VERSION,
        "law": law,
        "suite": {
            "title": suite.title,
            "version": suite.version,
            "deadline": suite.deadline,
            "tol": suite.tol,
            "runs": suite.runs,
            "seed": suite.seed,
            "document": suite.document,
            **({"position_tol": suite.position_tol} if flights else {}),
        },
        "package": package_version(),
        "law_parameters": parameters,
        "law_source": closure_digest(cls),
        "seeds": {
            "root": suite.seed,
            "runs": "initial states and draws of run j: SeedSequence(root, spawn_key=(j,))",
            "sensor noise and random disturbances": "their own seed, stream of run j",
            **({"dryden wind": "its own seed, run = j (a flight track)"} if flights else {}),
            "tuning": "runs j ≥ 100,000,000 of the same sweeps (prescribed.bench."
            "objective), none of them scored",
        },
        "tuning": tuning,
        "backend": "auto",
        "cpu": cpu(),
        "provenance": provenance,
        "tracks": summaries,
    }
    law_folder.mkdir(parents=True, exist_ok=True)
    atomic_write_text(law_folder / "card.json", json.dumps(card, indent=2) + "\n")
    card["_reused"] = reused  # not written: what this call read back instead of running
    return card


def _flatten(node, prefix=""):
    """{dotted key: leaf} of a nested JSON value."""
    if isinstance(node, dict):
        out = {}
        for key, value in node.items():
            out.update(_flatten(value, f"{prefix}.{key}" if prefix else str(key)))
        return out
    return {prefix: node}


def _same(a, b) -> bool:
    if (
        isinstance(a, bool)
        or isinstance(b, bool)
        or not (isinstance(a, int | float) and isinstance(b, int | float))
    ):
        return a == b
    return bool(np.isclose(a, b, rtol=CHECK_RTOL, atol=CHECK_ATOL, equal_nan=True))


def compare_cards(recorded: dict, rerun: dict) -> list[str]:
    """Every figure (track summaries and law parameters) that differs between two cards,
    as ``"key: recorded X, rerun Y"``; empty when they agree."""
    differences = []
    for part in ("tracks", "law_parameters"):
        mine, theirs = _flatten(recorded.get(part), part), _flatten(rerun.get(part), part)
        for key in dict.fromkeys([*mine, *theirs]):
            if key not in mine or key not in theirs:
                where = "only in the rerun" if key in theirs else "not in the rerun"
                differences.append(f"{key}: {where}")
            elif not _same(mine[key], theirs[key]):
                differences.append(f"{key}: recorded {mine[key]!r}, rerun {theirs[key]!r}")
    return differences


def code_changes(recorded: dict, rerun: dict) -> list[str]:
    """What differs in the code behind two cards (package version, the law's source hash),
    whether or not the figures changed with it."""
    return [
        f"{key}: recorded {recorded.get(key)!r}, rerun {rerun.get(key)!r}"
        for key in ("package", "law_source")
        if recorded.get(key) != rerun.get(key)
    ]


def check_card(path, workdir, progress=True) -> tuple[list[str], list[str]]:
    """Rerun the law and suite a card records into ``workdir``; the figures that differ
    (:func:`compare_cards`) and the changes of code (:func:`code_changes`).

    Raises
    ------
    ValueError
        The card cannot be read or records no suite.
    """
    path = Path(path)
    try:
        card = json.loads(path.read_text(encoding="utf-8"))
        suite_record = card["suite"]
        law = card["law"]
        document = suite_record["document"]
    except (OSError, ValueError, KeyError, TypeError) as exc:
        raise ValueError(f"{path}: not a bench card ({type(exc).__name__}: {exc})") from None
    suite = suite_from_document(document, folders=(Path.cwd(),))
    suite = suite.with_runs(suite_record.get("runs"), suite_record.get("seed"))
    tracks = list(card.get("tracks") or {}) or None
    rerun = bench_law(
        suite, law, workdir, progress=progress, tracks=tracks, tuning=card.get("tuning")
    )  # a tuned law is rerun with its parameters
    return compare_cards(card, rerun), code_changes(card, rerun)
