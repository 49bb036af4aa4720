"""The paper cases' records, figures and table, shared by the reproduction's sections."""

from __future__ import annotations

import numpy as np

from prescribed.output.files import save_figure
from prescribed.study.compare import markdown_table

FIGURES = (("attitude", "Θ and Θd"), ("errors", "tracking errors z1"), ("torque", "control law τ"))


def case_record(label, scenario, result, method_name):
    """Metrics of the first run plus the pre-ts peaks, as a JSON-ready dict.

    ``scenario`` is a loaded paper scenario (its law has ``ts`` and ``after_ts``),
    ``result`` its :class:`~prescribed.sim.result.SimResult`, ``method_name`` a label.
    """
    ts = scenario.controller.ts
    n = int(result.rows[0])
    t = result.time[:n]
    before = t < ts
    err = np.max(np.abs(result.error[0, :n]), axis=1)
    tau = np.max(np.abs(result.torque[0, :n]), axis=1)
    rec = {
        "case": label,
        "ts": ts,
        "enters": scenario.disturbance.enters.value,
        "disturbance": "none" if scenario.disturbance.is_zero else "paper",
        "after_ts": scenario.controller.after_ts.value,
        "eta1": getattr(scenario.controller, "eta1", None),
        "method": method_name,
        "dt": scenario.method.dt,
    }
    rec.update(result.metrics_of(0))
    rec["peak_error_before_ts"] = float(err[before].max()) if before.any() else None
    rec["peak_torque_before_ts"] = float(tau[before].max()) if before.any() else None
    return rec


def case_figures(out, label, scenario, result, first_fig):
    """Figs. ``first_fig`` … ``first_fig + 2`` of a case (attitude, errors, torque) in ``out``;
    their paths relative to ``out``'s parent."""
    import matplotlib

    matplotlib.use("Agg")

    from prescribed.output import plots

    ts = scenario.controller.ts
    drawers = (plots.plot_attitude, plots.plot_errors, plots.plot_torque)
    names = []
    for offset, ((stem, what), draw) in enumerate(zip(FIGURES, drawers, strict=True)):
        number = first_fig + offset
        title = f"Fig. {number}: {what}, ts = {ts:g} s ({scenario.title})"
        fig = draw(result, deadline=ts, title=title)
        base = out / f"fig{number}_{stem}_ts{ts:g}"
        save_figure(fig, base)
        names.append(f"{base.relative_to(out.parent)}.png")
    return names


CASE_COLUMNS = (
    ("case", "case", None),
    ("status", "status", None),
    ("error_at_ts", "max\\|z1\\| at ts", ".2e"),
    ("peak_error_before_ts", "peak max\\|z1\\| before ts", ".3g"),
    ("steady_error", "steady max\\|z1\\| (t ≥ ts+5)", ".3g"),
    ("settling_time", "settling (s)", ".3g"),
    ("peak_torque", "peak \\|τ\\| (N·m)", ".3g"),
    ("torque_energy", "∫‖τ‖² dt", ".3g"),
    ("iae", "IAE (rad·s)", ".3g"),
    ("end_time", "end (s)", ".4g"),
)


def case_table(records) -> str:
    """A Markdown table of case records (:func:`case_record`), one row each."""
    return markdown_table(records, CASE_COLUMNS)
