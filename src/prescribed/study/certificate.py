"""The certificate of a sweep: how often a claim held, with a confidence bound, and figures.

The claim tested is "max|z1| ≤ tol at ts from any sampled initial state". A
run counts as a success when it ends ``ok`` with ``error_at_ts ≤ tol``. A run
whose sampled scenario is invalid (status ``invalid``) did not test the claim:
it is counted in a column of its own and left out of n. With k failures in
the n valid runs the report gives the Clopper-Pearson 95 % upper bound on the
failure probability (about 3/n, the rule of three, when k = 0).
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from ..output.files import atomic_write_text, save_figure
from ..output.text import format_value as _fmt
from .quantiles import percentiles


def failure_upper_bound(failures: int, runs: int, confidence: float = 0.95) -> float:
    """One-sided Clopper-Pearson upper bound on the failure probability.

    The ``confidence`` quantile of Beta(failures + 1, runs − failures), through
    :func:`scipy.special.betaincinv` (what ``scipy.stats.beta.ppf`` computes, without
    importing ``scipy.stats``, which takes about half a second).
    """
    from scipy.special import betaincinv

    if runs == 0:
        return float("nan")
    if failures >= runs:
        return 1.0
    return float(betaincinv(failures + 1, runs - failures, confidence))


def _percent(fraction: float | None) -> str:
    return "—" if fraction is None else f"{100 * fraction:.1f} %"


def _cell_label(sweep, cell: int) -> str:
    values = sweep.cell(cell)
    return ", ".join(f"{k} = {v}" for k, v in values.items()) or "all runs"


def _cell_deadline(sweep, cell: int, fallback):
    """The ts at which the cell's runs were read: their law's, else the base scenario's."""
    from ..scenario import ScenarioError

    try:
        own = sweep.parse(sweep.document(cell * sweep.runs)[0]).deadline
    except ScenarioError:
        own = None
    if own is not None:
        return own
    base = sweep.base_deadline()
    return base if base is not None else fallback


def summarise(table, sweep, tol: float, deadline) -> list[dict]:
    """One record per grid cell: statuses, success fraction and bound, percentiles."""
    records = []
    for cell, group in table.groupby("cell", sort=True):
        n = len(group)
        ok = group["status"] == "ok"
        invalid = int((group["status"] == "invalid").sum())
        valid = n - invalid  # the runs that tested the claim
        cell_tol = float(sweep.cell(int(cell)).get("metrics.tol", tol))  # a grid axis, or the base
        success = ok & (group["error_at_ts"] <= cell_tol)
        failures = int(valid - success.sum())
        settled = group["settling_time"][ok]
        reached = group["reach_time"][ok]
        # a varied ts is a column of its own; otherwise every run of the cell has the same one
        cell_deadline = _cell_deadline(sweep, int(cell), deadline)
        ts = (
            group["controller.ts"][ok]
            if "controller.ts" in group
            else (cell_deadline if cell_deadline is not None else np.nan)
        )
        if "controller.ts" in group:  # the ts the valid runs had (all runs' if none was valid)
            tested = group["status"] != "invalid"
            every_ts = group["controller.ts"][tested] if tested.any() else group["controller.ts"]
        else:
            every_ts = ts
        if np.ndim(every_ts) and len(every_ts.dropna()):
            lo, hi = float(np.min(every_ts)), float(np.max(every_ts))
            cell_ts = lo if lo == hi else [lo, hi]
        else:
            cell_ts = None if np.ndim(every_ts) or not np.isfinite(every_ts) else float(every_ts)
        rec = {
            "cell": int(cell),
            "label": _cell_label(sweep, int(cell)),
            "ts": cell_ts,
            "tol": cell_tol,
            "runs": n,
            "invalid": invalid,
            "valid": valid,
            "statuses": {str(k): int(v) for k, v in group["status"].value_counts().items()},
            "success": int(success.sum()),
            "failures": failures,
            # None (null in the JSON) when no run tested the claim
            "success_fraction": float(success.sum() / valid) if valid else None,
            "failure_upper_bound_95": failure_upper_bound(failures, valid) if valid else None,
            "never_settled": int(ok.sum() - np.isfinite(settled).sum()),
            "settled_by_ts": int((settled <= ts).sum()) if np.all(np.isfinite(ts)) else None,
            "reached_by_ts": int((reached <= ts).sum()) if np.all(np.isfinite(ts)) else None,
            "settling_time": percentiles(settled, (50, 95, 99)),
            "reach_time": percentiles(reached, (50, 95, 99)),
            "error_at_ts": percentiles(group["error_at_ts"][ok], (50, 95, 99)),
            "steady_error": percentiles(group["steady_error"][ok], (50, 95, 99)),
            "peak_torque": percentiles(group["peak_torque"][ok], (50, 95, 99)),
        }
        records.append(rec)
    return records


def _ts_text(ts) -> str:
    if ts is None:
        return "—"
    if isinstance(ts, list):
        return f"{_fmt(ts[0])}–{_fmt(ts[1])}"
    return _fmt(ts)


def render(records, sweep, tol, deadline) -> str:
    """certificate.md."""
    shown = {str(r["ts"]) for r in records}
    tols = {r["tol"] for r in records}
    tol_text = f"{tols.pop()} rad" if len(tols) == 1 else "each cell's metrics.tol"
    at = (
        f"at ts = {deadline} s"
        if len(shown) <= 1 and deadline is not None
        else "at each cell's ts (column ts)"
    )
    lines = [
        f"# Certificate: {sweep.title or 'sweep'}",
        "",
        f"{sweep.total} runs ({sweep.runs} per cell, seed {sweep.seed}). Claim: max|z1| ≤ "
        f"{tol_text} {at} from every sampled initial state. A run succeeds when "
        "its status is `ok` and its error at ts is within the tolerance. A run whose sampled "
        "scenario is invalid did not test the claim: it is counted under *invalid* and left "
        "out of the success fraction and the bound. The bound is the "
        "Clopper-Pearson 95 % upper bound on the failure probability. The reach time is "
        "the first instant with max|z1| < tol; the settling time also asks the error to "
        "stay below tol to the end of the run.",
        "",
        "| cell | ts (s) | runs | invalid | statuses | success | failure bound (95 %) | "
        "reached tol by ts | "
        "reach time p50 / p95 / max (s) | settled by ts | never settled | "
        "max\\|z1\\| at ts p95 / max (rad) | steady error p95 (rad) | "
        "peak \\|τ\\| p50 / p95 / max (N·m) |",
        "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for r in records:
        rt, at, ss, pk = r["reach_time"], r["error_at_ts"], r["steady_error"], r["peak_torque"]
        statuses = ", ".join(f"{k} {v}" for k, v in sorted(r["statuses"].items()))
        lines.append(
            f"| {r['label']} | {_ts_text(r['ts'])} | {r['runs']} | {r['invalid']} | {statuses} | "
            f"{r['success']} "
            f"({_percent(r['success_fraction'])}) | {_fmt(r['failure_upper_bound_95'], '.2g')} | "
            f"{_fmt(r['reached_by_ts'], 'd')} | "
            f"{_fmt(rt['p50'])} / {_fmt(rt['p95'])} / {_fmt(rt['max'])} | "
            f"{_fmt(r['settled_by_ts'], 'd')} | {r['never_settled']} | "
            f"{_fmt(at['p95'], '.2e')} / {_fmt(at['max'], '.2e')} | {_fmt(ss['p95'])} | "
            f"{_fmt(pk['p50'])} / {_fmt(pk['p95'])} / {_fmt(pk['max'])} |"
        )
    lines += ["", "## What this says", ""]
    for r in records:
        failures, valid = r["failures"], r["valid"]
        apart = (
            f" {r['invalid']} runs had an invalid sampled scenario and are not counted."
            if r["invalid"]
            else ""
        )
        if valid == 0:
            lines.append(f"- {r['label']}: no valid run, so the claim was not tested.{apart}")
            continue
        every = "every valid run" if r["invalid"] else "every run"
        verdict = f"holds in {every}" if failures == 0 else f"fails in {failures} runs"
        lines.append(
            f"- {r['label']}: the claim {verdict} ({r['success']} of {valid} succeed); the "
            f"failure probability is at most {_fmt(r['failure_upper_bound_95'], '.2g')} "
            f"at 95 % confidence.{apart}"
        )
    lines += [
        "",
        "Figures: [reach_time.png](reach_time.png), [settling.png](settling.png), "
        "[error_at_ts.png](error_at_ts.png), "
        "[peak_torque.png](peak_torque.png), "
        "[settling_vs_initial_error.png](settling_vs_initial_error.png).",
        "",
    ]
    return "\n".join(lines)


#: Fixed margins of the certificate's figures (their labels are short): a constrained
#: layout would cost a third of the time the ten figure files take.
_MARGINS = {"left": 0.1, "right": 0.98, "bottom": 0.13, "top": 0.97}


def _figures(table, sweep, tol, deadline, out: Path):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    cells = sorted(table["cell"].unique())

    def hist(column, xlabel, name, log=False, line=None):
        fig, ax = plt.subplots(figsize=(7, 4))
        fig.subplots_adjust(**_MARGINS)
        for cell in cells:
            v = table.loc[(table["cell"] == cell) & (table["status"] == "ok"), column]
            v = v[np.isfinite(v)]
            if log:
                v = np.log10(np.maximum(v, 1e-300))
            if len(v):  # one filled outline per cell, not 40 bar patches: a fifth of the time
                counts, edges = np.histogram(v, bins=40)
                ax.stairs(counts, edges, fill=True, alpha=0.6, label=_cell_label(sweep, int(cell)))
        if line is not None:
            ax.axvline(np.log10(line) if log else line, color="k", ls="--", lw=1)
        ax.set_xlabel(f"log10 {xlabel}" if log else xlabel)
        ax.set_ylabel("runs")
        if ax.get_legend_handles_labels()[0]:
            ax.legend(fontsize=7)
        ax.grid(True, alpha=0.3)
        save_figure(fig, out / name)

    hist("reach_time", "reach time: first max|z1| < tol (s)", "reach_time", line=deadline)
    hist("settling_time", "settling time (s)", "settling", line=deadline)
    hist("error_at_ts", "max|z1| at ts (rad)", "error_at_ts", log=True, line=tol)
    hist("peak_torque", "peak |τ| (N·m)", "peak_torque", log=True)
    fig, axes = plt.subplots(1, 2, figsize=(11, 4))
    fig.subplots_adjust(wspace=0.22, **_MARGINS)
    for cell in cells:
        g = table[(table["cell"] == cell) & (table["status"] == "ok")]
        label = _cell_label(sweep, int(cell))
        for ax, column in zip(axes, ("reach_time", "settling_time"), strict=True):
            # markers of one line, drawn from one cached stamp (a scatter draws each point's
            # path); thousands of points: an image inside the PDF
            ax.plot(
                g["initial_error_norm"],
                g[column],
                "o",
                ms=2.2,
                alpha=0.6,
                mew=0,
                label=label,
                rasterized=True,
            )
    for ax, what in zip(axes, ("reach time (s)", "settling time (s)"), strict=True):
        if deadline is not None:
            ax.axhline(deadline, color="k", ls="--", lw=1, label="ts")
        ax.set_xlabel("‖z1(0)‖ (rad)")
        ax.set_ylabel(what)
        ax.grid(True, alpha=0.3)
    ax = axes[0]
    if ax.get_legend_handles_labels()[0]:
        ax.legend(fontsize=7)
    ax.grid(True, alpha=0.3)
    save_figure(fig, out / "settling_vs_initial_error")


def write_certificate(table, sweep, out) -> list[dict]:
    """Write certificate.md, certificate.json and the figures; returns the records."""
    out = Path(out)
    base = sweep.parse(sweep.base)  # files and modules it names are found beside it
    deadline = base.deadline
    records = summarise(table, sweep, base.tol, deadline)
    atomic_write_text(out / "certificate.json", json.dumps(records, indent=2) + "\n")
    atomic_write_text(out / "certificate.md", render(records, sweep, base.tol, deadline))
    tols = {r["tol"] for r in records}
    _figures(table, sweep, tols.pop() if len(tols) == 1 else base.tol, deadline, out)
    return records
