"""Running a sweep: chunk files written atomically, resume, local or Dask executors.

Each chunk of runs is computed by :func:`prescribed.study.sweep.run_chunk`, a pure
function of the sweep and the run range, and written to
``DIR/chunks/chunk-<start>-<stop>.parquet`` by a rename. A killed sweep
leaves only complete chunks, and ``--resume`` computes the missing ones. On
``--resume`` every chunk already there is read back first; one that cannot be
read, or does not hold exactly its runs, is deleted (with a warning on stderr)
and computed again. A damaged ``sweep.json`` is refused with one line, since
without it the chunks cannot be tied to the sweep file. ``sweep.json`` records the
sweep's provenance (:mod:`prescribed.provenance`: the source of every block and
helper it reaches, the files it reads, the versions and the backend); ``--resume``
after any of them changed is refused with one line naming the first change.
``DIR/runs.parquet`` is assembled from the chunks in run order, so it is
the same whatever the chunking, the workers or the executor.
"""

from __future__ import annotations

import io
import json
from pathlib import Path

from ..output.files import atomic_write_bytes, atomic_write_text
from ..provenance import changed
from .sweep import Sweep, chunk_bounds, prepare_chunk, run_chunk, simulate_chunk

DASK_CONNECT_TIMEOUT = 10.0
"""Seconds to wait for a Dask scheduler before giving up."""


class SweepError(RuntimeError):
    """A sweep folder that cannot be used as asked (names the option to use)."""


def _chunk_path(out: Path, start: int, stop: int) -> Path:
    return out / "chunks" / f"chunk-{start:09d}-{stop:09d}.parquet"


def _parquet_bytes(frame) -> bytes:
    buffer = io.BytesIO()
    frame.to_parquet(buffer, index=False)
    return buffer.getvalue()


def _damaged(path: Path, out: Path, what: str) -> SweepError:
    return SweepError(
        f"{path} is damaged ({what}); it identifies the sweep, so the chunks in "
        f"{out} cannot be checked: remove {out} or choose another --out, and run "
        "the sweep again"
    )


def _read_manifest(path: Path, out: Path) -> dict:
    """The parsed ``sweep.json``, or a :class:`SweepError` saying what is wrong with it."""
    try:
        text = path.read_text(encoding="utf-8")
    except UnicodeDecodeError:
        raise _damaged(path, out, "not UTF-8 text") from None
    except OSError as exc:
        raise _damaged(path, out, f"cannot be read: {exc.strerror or exc}") from None
    if not text.strip():
        raise _damaged(path, out, "empty file")
    try:
        theirs = json.loads(text)
    except ValueError as exc:
        raise _damaged(path, out, f"not JSON: {exc}") from None
    if not isinstance(theirs, dict):
        raise _damaged(path, out, f"not a JSON object but {type(theirs).__name__}")
    rules = {
        "fingerprint": (str, "a string"),
        "runs": (int, "a positive integer"),
        "chunk": (int, "a positive integer"),
    }
    for key, (kind, rule) in rules.items():
        value = theirs.get(key)
        bad = not isinstance(value, kind) or isinstance(value, bool)
        if bad or (kind is int and value < 1):
            got = "nothing" if key not in theirs else repr(value)
            raise _damaged(path, out, f"{key} must be {rule}, got {got}")
    return theirs


def _manifest(out: Path, sweep: Sweep, resume: bool) -> int:
    """Check or write ``sweep.json``; returns the chunk size to use."""
    path = out / "sweep.json"
    mine = {
        "fingerprint": sweep.fingerprint(),
        "runs": sweep.total,
        "chunk": sweep.chunk,
        "provenance": sweep.provenance(),
    }
    if path.exists() or path.is_symlink():
        theirs = _read_manifest(path, out)
        if not resume:
            raise SweepError(
                f"{out} already holds a sweep: pass --resume to continue it, "
                "or choose another --out"
            )
        recorded = theirs.get("provenance")
        if not isinstance(recorded, dict):
            raise SweepError(
                f"cannot resume: {path} records no provenance (the code the sweep "
                "ran is unknown); choose another --out"
            )
        difference = changed(recorded, mine["provenance"])
        if difference is not None:
            raise SweepError(
                f"cannot resume: {difference} since the sweep started; choose "
                "another --out, or undo the change"
            )
        if theirs["fingerprint"] != mine["fingerprint"] or theirs["runs"] != sweep.total:
            raise SweepError(f"{out} holds a different sweep: --resume needs the same sweep file")
        before, now = recorded.get("lanes"), mine["provenance"].get("lanes")
        if before and now and now not in str(before).split("; then "):
            # chunks from two machines: name both (the record is the sweep's cached one)
            mine["provenance"]["lanes"] = f"{before}; then {now}"
            record = {**theirs, "provenance": mine["provenance"]}
            atomic_write_text(path, json.dumps(record, indent=2) + "\n")
        return theirs["chunk"]
    out.mkdir(parents=True, exist_ok=True)
    atomic_write_text(path, json.dumps(mine, indent=2) + "\n")
    return sweep.chunk


def _chunk_problem(path: Path, start: int, stop: int) -> str | None:
    """Why the chunk file ``path`` cannot be used for runs [start, stop), or None."""
    import numpy as np
    import pandas as pd

    try:
        frame = pd.read_parquet(path)
    except Exception as exc:  # pyarrow raises several kinds for a damaged file
        first = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
        return f"cannot be read: {first}"
    if len(frame) != stop - start:
        return f"{len(frame)} rows instead of {stop - start}"
    if "run" not in frame or not np.array_equal(frame["run"].to_numpy(), np.arange(start, stop)):
        return f"its rows are not runs {start} to {stop - 1}"
    return None


def _drop_damaged_chunks(out: Path, bounds) -> None:
    """Delete every existing chunk file that cannot be read back, saying so on stderr."""
    import sys

    for start, stop in bounds:
        path = _chunk_path(out, start, stop)
        if not (path.exists() or path.is_symlink()):
            continue
        problem = _chunk_problem(path, start, stop)
        if problem is None:
            continue
        try:
            path.unlink()
        except OSError as exc:
            raise SweepError(
                f"{path} is damaged ({problem}) and cannot be removed "
                f"({exc.strerror or exc}): remove it and run again with --resume"
            ) from None
        print(
            f"prescribed: warning: {path} was damaged ({problem}); removed, its runs are "
            "computed again",
            file=sys.stderr,
        )


def run_sweep(sweep: Sweep, out, resume=False, workers=None, dask=None, progress=True):
    """Run every missing chunk, then write ``runs.parquet`` and the first
    ``sweep.trajectories`` runs' full trajectories (:func:`keep_trajectories`); returns
    the table.

    Parameters
    ----------
    sweep : Sweep
    out : path
        Output folder.
    resume : bool
        Continue a sweep already in ``out``.
    workers : int, optional
        Threads for the local executor (default: all cores).
    dask : str, optional
        ``"local"`` for a ``distributed.LocalCluster`` or a scheduler address.
    progress : bool
        Show a progress bar (runs/s, ETA) on a terminal.
    """
    import pandas as pd
    from tqdm import tqdm

    out = Path(out)
    chunk = _manifest(out, sweep, resume)
    (out / "chunks").mkdir(exist_ok=True)
    bounds = chunk_bounds(sweep.total, chunk)
    if resume:
        _drop_damaged_chunks(out, bounds)
    pending = [b for b in bounds if not _chunk_path(out, *b).exists()]
    done = sweep.total - sum(b - a for a, b in pending)
    bar = tqdm(
        total=sweep.total,
        initial=done,
        unit="run",
        desc="sweep",
        smoothing=0.1,
        disable=None if progress else True,
    )
    chunks = _execute(sweep, pending, workers, dask)
    try:
        for (start, stop), frame in chunks:
            atomic_write_bytes(_chunk_path(out, start, stop), _parquet_bytes(frame))
            bar.update(stop - start)
    finally:
        chunks.close()  # a sweep stopped by an error gives back threads and clusters now
        bar.close()
    frames = []
    for b in bounds:
        path = _chunk_path(out, *b)
        try:
            frames.append(pd.read_parquet(path))
        except Exception as exc:  # damaged after it was written or checked
            raise SweepError(
                f"{path} cannot be read ({type(exc).__name__}): remove it and run "
                "again with --resume to compute it again"
            ) from None
    table = pd.concat(frames, ignore_index=True)
    atomic_write_bytes(out / "runs.parquet", _parquet_bytes(table))
    keep_trajectories(sweep, out)
    return table


def warm_up(sweep: Sweep) -> None:
    """Compile (or load from the cache) what the sweep's first run needs: a one-step run.

    Run before timing a sweep, so that its rate counts the simulation alone.
    """
    import dataclasses

    from ..scenario import ScenarioError
    from ..sim.metrics import MetricSpec
    from ..sim.simulate import Adaptive, pack, run_packed

    if sweep.flight:
        from .flight_chunks import warm_up_flights

        warm_up_flights(sweep)
        return
    try:
        sc = sweep.parse(sweep.document(0)[0])
    except ScenarioError:
        return
    if isinstance(sc.method, Adaptive):
        return
    batch = pack(
        sc.plant,
        sc.controller,
        sc.reference,
        sc.disturbance,
        sc.initial,
        MetricSpec(tol=sc.tol),
        sc.actuator,
        sc.sensors,
    )
    run_packed(batch, sc.method.dt, dataclasses.replace(sc.method, record_every=0))


def keep_trajectories(sweep: Sweep, out) -> list[Path]:
    """Fly the first ``sweep.trajectories`` runs again with full recording, into
    ``out/trajectories/run-NNNNNN/`` (the same runs: seeds and noise by run index).

    A run whose document is invalid is skipped. Returns the folders written.
    """
    from ..scenario.schema import ScenarioError
    from ..sim.metrics import MetricSpec
    from ..sim.simulate import pack, run_packed

    if sweep.flight:  # as `prescribed run` writes a flight
        from .flight_chunks import keep_flight_trajectories

        return keep_flight_trajectories(sweep, out)
    written = []
    for index in range(min(sweep.trajectories, sweep.total)):
        try:
            sc = sweep.parse(sweep.document(index)[0])
        except ScenarioError:
            continue
        spec = MetricSpec(tol=sc.tol, deadline=sc.deadline)
        batch = pack(
            sc.plant,
            sc.controller,
            sc.reference,
            sc.disturbance,
            sc.initial,
            spec,
            sc.actuator,
            sc.sensors,
            first_run=index,
        )
        folder = Path(out) / "trajectories" / f"run-{index:06d}"
        run_packed(batch, sc.duration, sc.method).save(folder)
        written.append(folder)
    return written


def _pipelined(sweep, pending):
    """Local chunks, preparing chunk n + 1 in a thread while chunk n simulates.

    The numba kernel releases the GIL, so sampling and validation overlap it. The lanes
    are four to five times faster and keep both cores busy: a thread beside them slows
    them more than it saves (a 10,000-run sweep took 11.3-11.4 s pipelined against
    10.6-11.1 s one chunk after the other), so their chunks are prepared in turn.
    """
    from concurrent.futures import ThreadPoolExecutor

    if sweep.backend != "numba":
        for bounds in pending:
            yield bounds, simulate_chunk(prepare_chunk(sweep, *bounds))
        return
    with ThreadPoolExecutor(max_workers=1) as pool:
        upcoming = pool.submit(prepare_chunk, sweep, *pending[0]) if pending else None
        for i, bounds in enumerate(pending):
            prepared = upcoming.result()
            if i + 1 < len(pending):
                upcoming = pool.submit(prepare_chunk, sweep, *pending[i + 1])
            yield bounds, simulate_chunk(prepared)


def _execute(sweep, pending, workers, dask):
    """Yield ((start, stop), frame) for each pending chunk, in completion order."""
    if dask is None:
        if not workers:
            yield from _pipelined(sweep, pending)
            return
        import numba

        before = numba.get_num_threads()
        numba.set_num_threads(max(1, min(int(workers), numba.config.NUMBA_NUM_THREADS)))
        try:
            yield from _pipelined(sweep, pending)
        finally:  # the caller's thread count is back once the sweep ends, or stops
            numba.set_num_threads(before)
        return
    from distributed import Client, LocalCluster, as_completed

    cluster = (
        LocalCluster(
            n_workers=workers or 2, threads_per_worker=1, processes=True, dashboard_address=None
        )
        if dask == "local"
        else None
    )
    try:
        client = Client(cluster if cluster is not None else dask, timeout=DASK_CONNECT_TIMEOUT)
    except (OSError, TimeoutError, ValueError) as exc:
        if cluster is not None:
            cluster.close()
        raise SweepError(
            f"--dask {dask}: cannot connect to the scheduler "
            f"({type(exc).__name__}: {str(exc).splitlines()[0] if str(exc) else ''})"
        ) from None
    try:
        futures = {client.submit(run_chunk, sweep, a, b, pure=False): (a, b) for a, b in pending}
        for future in as_completed(futures):
            yield futures[future], future.result()
    finally:
        client.close()
        if cluster is not None:
            cluster.close()
