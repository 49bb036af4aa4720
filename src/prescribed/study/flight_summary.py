"""The summary of a flight sweep: per grid cell, how the runs ended and how well they flew.

A flight has no deadline and no claim to certify, so a flight sweep's report gives,
per cell, the run count, the count of each status (``ok``, ``crashed``, ``flyaway``,
``diverged``, ``law_error``, ``invalid``) and the 50th and 95th percentiles and the
maximum of :data:`SUMMARISED` over the runs that end ``ok``
(:func:`numpy.percentile`, linear interpolation): position RMSE and maximum position
error (m), attitude RMSE (rad) and the time the allocation clipped the command to the
rotor limits (s). Written as ``summary.json``, ``summary.md`` and histograms of the
position RMSE and the maximum position error per cell.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from ..output.files import atomic_write_text, save_figure
from ..output.text import format_value as _fmt
from .certificate import _MARGINS
from .quantiles import percentiles

#: The metrics summarised per cell, with their units.
SUMMARISED = {
    "position_rmse": "m",
    "position_max_error": "m",
    "attitude_rmse": "rad",
    "saturation_time": "s",
}


def _label_parts(key: str, value, options: list) -> list[str]:
    """``key = value`` where a grid key's ``options`` differ; for whole tables, only the
    fields in which they differ (``wind.sigma = [1, 1, 0.5]``)."""
    if not all(isinstance(o, dict) for o in options):
        return [f"{key} = {value}"]
    names = dict.fromkeys(name for o in options for name in o)
    return [
        f"{key}.{name} = {value.get(name)}"
        for name in names
        if any(o.get(name) != options[0].get(name) for o in options)
    ]


def cell_label(sweep, cell: int) -> str:
    """Cell ``cell`` by the grid keys whose values differ between cells ("all runs" for
    a sweep without such a key)."""
    parts = []
    for key, value in sweep.cell(cell).items():
        options = sweep.grid[key]
        if len(options) > 1:
            parts += _label_parts(key, value, options)
    return ", ".join(parts) or "all runs"


def constants(sweep) -> str:
    """The grid keys of one value, set in every cell, as ``key = value, …`` ("" if none)."""
    return ", ".join(f"{k} = {v[0]}" for k, v in sorted(sweep.grid.items()) if len(v) == 1)


def summarise(table, sweep) -> list[dict]:
    """One record per grid cell (see the module docstring), in cell order.

    Parameters
    ----------
    table : pandas.DataFrame
        ``runs.parquet``'s rows: ``cell``, ``status`` and the metrics.
    sweep : prescribed.study.sweep.Sweep
    """
    records = []
    for cell in range(sweep.cell_count):
        group = table[table["cell"] == cell]
        ok = group["status"] == "ok"
        statuses = {str(k): int(v) for k, v in group["status"].value_counts().sort_index().items()}
        record = {
            "cell": cell,
            "label": cell_label(sweep, cell),
            "values": sweep.cell(cell),
            "runs": len(group),
            "ok": int(ok.sum()),
            "statuses": statuses,
        }
        for name in SUMMARISED:
            record[name] = percentiles(group.loc[ok, name])
        records.append(record)
    return records


def render(records, sweep) -> str:
    """summary.md."""
    lines = [
        f"# Flight sweep: {sweep.title or 'summary'}",
        "",
        f"{sweep.total} flights ({sweep.runs} per cell, seed {sweep.seed}). Percentiles "
        "p50 / p95 / max are over the runs that end `ok`; a run ends `crashed` below the "
        "ground plane, `flyaway` beyond the flyaway distance, `invalid` when its sampled "
        "scenario is refused (its message is in runs.parquet)."
        + (f" Every cell sets {constants(sweep)}." if constants(sweep) else ""),
        "",
        "| cell | runs | statuses | position RMSE (m) | max position error (m) | "
        "attitude RMSE (rad) | saturation time (s) |",
        "|---|---|---|---|---|---|---|",
    ]
    for r in records:
        statuses = ", ".join(f"{k} {v}" for k, v in r["statuses"].items())
        parts = [" / ".join(_fmt(r[name][q]) for q in ("p50", "p95", "max")) for name in SUMMARISED]
        lines.append(f"| {r['label']} | {r['runs']} | {statuses} | {' | '.join(parts)} |")
    lines += [
        "",
        "Figures: [position_rmse.png](position_rmse.png), "
        "[position_max_error.png](position_max_error.png).",
        "",
    ]
    return "\n".join(lines)


def _figures(table, sweep, out: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    for column, xlabel in (
        ("position_rmse", "position RMSE (m)"),
        ("position_max_error", "max position error (m)"),
    ):
        fig, ax = plt.subplots(figsize=(7, 4))
        fig.subplots_adjust(**_MARGINS)
        for cell in range(sweep.cell_count):
            v = table.loc[(table["cell"] == cell) & (table["status"] == "ok"), column]
            v = v[np.isfinite(v)]
            if len(v):
                counts, edges = np.histogram(v, bins=40)
                ax.stairs(counts, edges, fill=True, alpha=0.6, label=cell_label(sweep, cell))
        ax.set_xlabel(xlabel)
        ax.set_ylabel("runs")
        if ax.get_legend_handles_labels()[0]:
            ax.legend(fontsize=7)
        ax.grid(True, alpha=0.3)
        save_figure(fig, out / column)


def write_summary(table, sweep, out) -> list[dict]:
    """Write summary.json, summary.md and the figures into ``out``; returns the records."""
    out = Path(out)
    records = summarise(table, sweep)
    atomic_write_text(out / "summary.json", json.dumps(records, indent=2, default=str) + "\n")
    atomic_write_text(out / "summary.md", render(records, sweep))
    _figures(table, sweep, out)
    return records


__all__ = ["SUMMARISED", "render", "summarise", "write_summary"]
