"""``prescribed tune``: a law's tunable fields searched by CMA-ES on a suite's tuning runs.

The search (the ``cma`` package, ask and tell) runs in the unit cube of the ranges
(:mod:`.space`), from the law's defaults, step :data:`SIGMA0`, population
4 + ⌊3 ln n⌋ for n fields, seeded with ``seed + 1`` (``cma`` reads 0 as "from the clock").
The defaults are evaluation 1 (generation 0); each later generation is one ask, its
candidates flown together (:func:`.objective.evaluate`, on the tuning runs, never the
bench's) and told their objectives. ``budget`` counts evaluations: the last generation
flies only what the budget leaves, and is not told.

``DIR/tune.json`` records the setup (kind, suite, tracks, runs, seed, ranges, limit);
``DIR/tuning.parquet`` every candidate (generation, position, its unit coordinates
``u.<field>``, its values, objective and constraint figures), rewritten whole after
each generation; ``DIR/best.toml`` the best candidate as a scenario file (the first
track's scenario, its ``[controller]`` the tuned law); ``DIR/convergence.png`` the best
objective against evaluations. Run again into the same folder, it replays: a fresh
CMA-ES with the same seed asks each recorded generation again, every candidate must
equal its recorded row, and is told the recorded scores; only what is missing is
flown. A folder holding another setup is refused.
"""

from __future__ import annotations

import hashlib
import io
import json
import math
from pathlib import Path

import numpy as np

from ..control.registry import law_class
from ..output.files import atomic_write_bytes, atomic_write_text
from .objective import DEFAULT_PEAK_TORQUE, MIN_SUCCESS, TUNING_FIRST_RUN, evaluate
from .space import default_of, tune_space
from .suite import Suite

#: The initial CMA-ES step, in the unit cube (a quarter of every range).
SIGMA0 = 0.25
#: Tuning runs per track and candidate (``--runs``).
DEFAULT_RUNS = 20
CMA_HINT = 'tuning needs the package cma: pip install -e ".[tune]" (or pip install "cma>=4")'


class TuneError(ValueError):
    """A tuning that cannot start or go on; the message is one line."""


def _cma():
    try:
        import cma
    except ImportError:
        raise ImportError(CMA_HINT) from None
    return cma


def setup_record(suite: Suite, kind: str, ranges: dict, runs: int, seed: int, limit: float) -> dict:
    """What determines every row of a tuning (:func:`tune` refuses a folder of another)."""
    document = json.dumps(suite.document, sort_keys=True, default=repr).encode()
    return {
        "kind": kind,
        "suite": suite.title,
        "suite_document": hashlib.sha256(document).hexdigest()[:16],
        "suite_seed": suite.seed,
        "tracks": [t.name for t in suite.tracks],
        "runs": runs,
        "seed": seed,
        "ranges": {n: r.as_list() for n, r in ranges.items()},
        "peak_torque_limit": limit,
        "min_success": MIN_SUCCESS,
        "first_run": TUNING_FIRST_RUN,
    }


def _recorded(out: Path, setup: dict) -> list[dict]:
    """The rows of an earlier tuning of the same setup in ``out`` (none if it holds none)."""
    import pandas as pd

    try:
        old = json.loads((out / "tune.json").read_text(encoding="utf-8"))["setup"]
    except (OSError, ValueError, KeyError, TypeError):
        return []
    for key, value in setup.items():
        if old.get(key) != value:
            raise TuneError(
                f"{out}: holds a tuning with {key} {old.get(key)!r}, not "
                f"{value!r}; choose another folder"
            )
    try:
        return pd.read_parquet(out / "tuning.parquet").to_dict("records")
    except (OSError, ValueError):
        return []


def _replayed(old: list[dict], asked, names, generation: int, out: Path) -> None:
    for i, (row, unit) in enumerate(zip(old, asked, strict=False)):
        if not np.array_equal([row[f"u.{n}"] for n in names], unit):
            raise TuneError(
                f"{out}/tuning.parquet: generation {generation} candidate {i} "
                "differs from a replay of the search (other code made it); "
                "choose another folder"
            )


def _rows(generation: int, first: int, units, values, scores) -> list[dict]:
    rows = []
    for i, (unit, given, found) in enumerate(zip(units, values, scores, strict=True)):
        row: dict = {"generation": generation, "candidate": first + i}
        row.update({f"u.{n}": float(u) for n, u in zip(given, unit, strict=True)})
        rows.append({**row, **given, **found})
    return rows


def check_tuning(
    kind: str,
    suite: Suite,
    budget: int,
    limit: float = DEFAULT_PEAK_TORQUE,
    ranges=None,
    max_bytes: int | None = None,
) -> tuple[type, dict]:
    """The law class and its ranges (:func:`.space.tune_space`), after checking the budget
    and the limit; raises TuneError or RangeError with one line, UnknownLawError for a kind
    that names no law."""
    if isinstance(budget, bool) or not isinstance(budget, int) or budget < 1:
        raise TuneError(f"budget: must be a whole number of evaluations ≥ 1, got {budget!r}")
    if not (isinstance(limit, int | float) and math.isfinite(limit) and limit > 0):
        raise TuneError(f"peak torque limit: must be a finite number of N·m > 0, got {limit!r}")
    flights = [t.name for t in suite.tracks if t.flight]
    if flights:
        raise TuneError(
            f"tracks.{flights[0]}: a flight track is scored, never tuned on; tuning flies "
            "attitude tracks only (choose them with --tracks)"
        )
    cls = law_class(kind, suite.folders)
    return cls, tune_space(cls, ranges, max_bytes)


def tune(
    kind: str,
    suite: Suite,
    out,
    budget: int,
    runs: int = DEFAULT_RUNS,
    seed: int = 0,
    limit: float = DEFAULT_PEAK_TORQUE,
    ranges=None,
    progress=True,
    max_bytes: int | None = None,
) -> dict:
    """Tune ``kind`` on every track of ``suite`` with ``budget`` evaluations into ``out``
    (see the module docstring); return ``{"best": row, "rows": [...], "reused": n}``.

    Parameters
    ----------
    ranges : path, optional
        A ranges file (its ``[tune]`` table replaces the ranges the law declares).
    limit : float
        The limit on the p95 peak torque, N·m.

    Raises
    ------
    TuneError, RangeError
        One-line messages (a bad budget, no tunable field, another setup in ``out``).
    ImportError
        Without the ``cma`` package (the message says how to install it).
    """
    from tqdm import tqdm

    cls, space = check_tuning(kind, suite, budget, limit, ranges, max_bytes)
    cma = _cma()
    out = Path(out)
    setup = setup_record(suite, kind, space, runs, seed, limit)
    recorded = _recorded(out, setup)
    out.mkdir(parents=True, exist_ok=True)
    atomic_write_text(out / "tune.json", json.dumps({"setup": setup}, indent=2) + "\n")
    n = len(space)
    start = {
        name: min(max(default_of(cls, name), r.low), r.high) for name, r in space.items()
    }  # the defaults, clipped into their ranges
    x0 = np.array([r.to_unit(start[name]) for name, r in space.items()])
    es = cma.CMAEvolutionStrategy(
        x0, SIGMA0, {"bounds": [[0.0] * n, [1.0] * n], "seed": seed + 1, "verbose": -9}
    )
    planned = 1 + math.ceil((budget - 1) / es.popsize)
    rows: list[dict] = []
    reused = 0
    bar = tqdm(total=planned, unit="gen", desc=f"tune {kind}", disable=None if progress else True)
    try:
        for generation in range(planned):
            asked = [x0] if generation == 0 else es.ask()
            take = asked[: budget - len(rows)]
            old = [r for r in recorded if r["generation"] == generation][: len(take)]
            _replayed(old, take, list(space), generation, out)
            new = take[len(old) :]
            reused += len(old)
            candidates = (
                [start][: len(new)]
                if generation == 0
                else [
                    {n: r.from_unit(u) for (n, r), u in zip(space.items(), x, strict=True)}
                    for x in new
                ]
            )
            scores = evaluate(suite, kind, candidates, runs, limit) if new else []
            rows += old + _rows(generation, len(old), new, candidates, scores)
            if new:
                _write_rows(out, rows)
            if generation > 0 and len(take) == len(asked):
                es.tell(asked, [r["objective"] for r in rows[-len(asked) :]])
            bar.update(1)
            bar.set_postfix(best=f"{min(r['objective'] for r in rows):.3g}")
    finally:
        bar.close()
    best = min(rows, key=lambda r: r["objective"])  # the first of equals
    write_best(out / "best.toml", suite, kind, cls, space, best, len(rows), runs, limit)
    write_convergence(out / "convergence.png", rows)
    record = {
        "setup": setup,
        "evaluations": len(rows),
        "generations": planned,
        "best": _plain_row(best),
        "initial": _plain_row(rows[0]),
    }
    atomic_write_text(out / "tune.json", json.dumps(record, indent=2) + "\n")
    return {
        "best": best,
        "rows": rows,
        "reused": reused,
        "parameters": {name: best[name] for name in space},
    }


def _plain_row(row: dict) -> dict:
    return {k: (v.item() if isinstance(v, np.generic) else v) for k, v in row.items()}


def _write_rows(out: Path, rows: list[dict]) -> None:
    import pandas as pd

    buffer = io.BytesIO()
    pd.DataFrame(rows).to_parquet(buffer, index=False)
    atomic_write_bytes(out / "tuning.parquet", buffer.getvalue())


def best_document(suite: Suite, kind: str, cls, parameters: dict) -> dict:
    """The first track's scenario flown by ``kind`` with ``parameters``: a scenario file."""
    import dataclasses

    fields = {f.name for f in dataclasses.fields(cls)}
    sweep = suite.sweep(suite.tracks[0], kind, fields, parameters)
    return sweep.base


def write_best(path: Path, suite, kind, cls, space, best, evaluations, runs, limit) -> None:
    """``best.toml``: :func:`best_document` of the best row, its figures in the header."""
    from ..studio.documents import toml_text

    parameters = {name: float(best[name]) for name in space}
    feasible = "" if best["feasible"] else " (breaks a constraint: no candidate kept them)"
    header = (
        f"prescribed tune {kind}: the best of {evaluations} evaluations{feasible}\n"
        f"on suite {suite.title} ({', '.join(t.name for t in suite.tracks)}), "
        f"{runs} tuning runs per track.\n"
        f"objective {best['objective']:.6g}: p95 max|z1| after the deadline "
        f"{best['error_after_deadline_p95']:.3g} rad, p95 peak torque "
        f"{best['peak_torque_p95']:.3g} N·m (limit {limit:g}), success "
        f"{best['success_rate']:.3f} (at least {MIN_SUCCESS:g}).\n"
        f"[controller] is the tuned law; the other tables are track "
        f"{suite.tracks[0].name}'s scenario."
    )
    text = toml_text(best_document(suite, kind, cls, parameters), header)
    atomic_write_text(path, text)


def write_convergence(path: Path, rows: list[dict]) -> None:
    """The best objective so far against evaluations, every candidate's beside it."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from .figures import _png

    values = np.array([r["objective"] for r in rows], dtype=float)
    feasible = np.array([bool(r["feasible"]) for r in rows])
    count = np.arange(1, len(rows) + 1)
    fig, ax = plt.subplots(figsize=(6, 3.8), layout="constrained")
    ax.scatter(count[feasible], values[feasible], s=10, color="C0", label="feasible")
    ax.scatter(count[~feasible], values[~feasible], s=10, color="0.6", label="infeasible")
    ax.step(count, np.minimum.accumulate(values), where="post", color="C3", label="best so far")
    ax.set_xlabel("evaluations")
    ax.set_ylabel("objective: log10 p95 max|z1| after deadline\n(> 3: a constraint broken)")
    ax.legend(fontsize=7)
    atomic_write_bytes(path, _png(fig))
