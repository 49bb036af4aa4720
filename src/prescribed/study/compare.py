"""``prescribed compare``: one scenario, several controllers (or control rates), side by side.

Every controller sees the same plant, reference, disturbance, actuator and
sensors. The scenario's own controller keeps its gains; the others take their
documented defaults, bound to the scenario's plant and actuator (see
:func:`~prescribed.from_plant`), and the scenario's ts where they have one.
``error_at_ts`` is read at the scenario controller's ts for every law, so the
columns compare like with like (at each law's own ts when the scenario's law
has none, as ``comparison.md`` then says).
"""

from __future__ import annotations

import csv
import dataclasses
import io
import json
import math
from pathlib import Path

from .._from_plant import bind
from ..control.registry import UnknownLawError, kind_of, law_class
from ..output.files import atomic_write_text, save_figure
from ..output.text import format_value, progress
from ..sim.simulate import FixedStep

COLUMNS = (
    ("controller", "controller", None),
    ("status", "status", None),
    ("settling_time", "settling (s)", ".3g"),
    ("settling_bound", "bound (s)", ".3g"),
    ("error_at_ts", "max\\|z1\\| at ts (rad)", ".2e"),
    ("error_after_ts", "max\\|z1\\| after ts (rad)", ".2e"),
    ("steady_error", "steady max\\|z1\\| (rad)", ".3g"),
    ("peak_torque", "peak \\|τ\\| (N·m)", ".3g"),
    ("torque_energy", "∫‖τ‖² dt", ".3g"),
    ("iae", "IAE (rad·s)", ".3g"),
    ("saturation_time", "saturated (s)", ".3g"),
    ("chattering", "chattering (N·m/s)", ".3g"),
)


def controller_for(name: str, scenario):
    """The controller ``name`` for this scenario (see the module docstring).

    ``name`` is a kind as in ``[controller] kind``: built-in, plugin or
    ``module:Class`` (searched in the scenario file's folder first).
    """
    if name == kind_of(scenario.controller):
        return scenario.controller
    search = [scenario.folder] if scenario.folder is not None else []
    try:
        cls = law_class(name, search)
    except UnknownLawError as exc:
        raise ValueError(str(exc)) from None
    fields = {f.name for f in dataclasses.fields(cls)}
    kwargs = {}
    if "ts" in fields and scenario.deadline is not None:
        kwargs["ts"] = scenario.deadline
    return bind(cls(**kwargs), scenario.plant, scenario.actuator)


def folder_name(name: str) -> str:
    """A folder name for a controller kind (``module:Class`` becomes ``module.Class``)."""
    return name.replace(":", ".").replace("/", "_")


def _record(name, controller, result):
    rec = {"controller": name}
    rec.update(result.metrics_of(0))
    bound = getattr(controller, "settling_bound", None)
    rec["settling_bound"] = bound if bound is None else float(bound)
    return rec


def markdown_table(records, columns=COLUMNS) -> str:
    """A Markdown table of ``records`` (dicts) with the given (key, title, format) columns."""
    lines = [
        "| " + " | ".join(title for _, title, _ in columns) + " |",
        "|" + "---|" * len(columns),
    ]
    for rec in records:
        cells = (format_value(rec.get(k), spec) for k, _, spec in columns)
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines)


def csv_text(records, keys) -> str:
    """CSV of ``records`` (dicts) with the columns ``keys``; None is written as an empty cell."""
    buffer = io.StringIO()
    writer = csv.DictWriter(buffer, fieldnames=list(keys), extrasaction="ignore")
    writer.writeheader()
    for rec in records:
        writer.writerow({k: ("" if rec.get(k) is None else rec.get(k)) for k in keys})
    return buffer.getvalue()


def _overlay(results, deadline, what, ylabel, title):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(3, 1, sharex=True, figsize=(8.0, 6.5), constrained_layout=True)
    for label, res in results.items():
        n = int(res.rows[0])
        values = res.error[0, :n] if what == "error" else res.torque[0, :n]
        for i, ax in enumerate(axes):
            ax.plot(res.time[:n], values[:, i], lw=1.0, label=label)
    for i, ax in enumerate(axes):
        ax.set_ylabel(ylabel[i])
        ax.grid(True, alpha=0.3)
        if deadline is not None:
            ax.axvline(deadline, color="0.4", ls="--", lw=0.9)
    axes[0].legend(fontsize=7, ncol=3)
    axes[0].set_title(title)
    axes[-1].set_xlabel("t (s)")
    return fig


def _figures(out, results, scenario, subtitle):
    from ..output.plots import plot_error_norms

    deadline = scenario.deadline
    save_figure(
        _overlay(
            results,
            deadline,
            "error",
            ("z1,φ (rad)", "z1,θ (rad)", "z1,ψ (rad)"),
            f"tracking errors — {subtitle}",
        ),
        out / "errors",
    )
    save_figure(
        _overlay(
            results,
            deadline,
            "torque",
            ("τ1 (N·m)", "τ2 (N·m)", "τ3 (N·m)"),
            f"commanded torque — {subtitle}",
        ),
        out / "torques",
    )
    norms = plot_error_norms(
        results,
        [deadline] if deadline else [],
        scenario.tol,
        title=f"max |z1|, log scale — {subtitle}",
    )
    save_figure(norms, out / "error_norms")


def compare(scenario, names, out: Path) -> list[dict]:
    """Run ``scenario`` with each controller in ``names``; write runs, figures and tables."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    controllers = {name: controller_for(name, scenario) for name in names}
    results, records = {}, []
    for i, (name, controller) in enumerate(controllers.items(), 1):
        progress(i, len(controllers), name)
        res = dataclasses.replace(scenario, controller=controller).simulate(
            deadline=scenario.deadline
        )
        res.save(out / folder_name(name))
        results[name] = res
        records.append(_record(name, controller, res))
    subtitle = scenario.title or "comparison"
    _figures(out, results, scenario, subtitle)
    keys = [k for k, _, _ in COLUMNS]
    atomic_write_text(out / "comparison.csv", csv_text(records, keys))
    atomic_write_text(out / "comparison.json", json.dumps(records, indent=2) + "\n")
    atomic_write_text(out / "comparison.md", render(records, scenario))
    return records


def render(records, scenario) -> str:
    """comparison.md: the table and what each column means."""
    actuator = "rotors (eq. 3, limits, lag)" if scenario.actuator.has_rotors else "ideal"
    dt = scenario.method.dt
    return "\n".join(
        [
            f"# Controller comparison: {scenario.title or 'scenario'}",
            "",
            f"Actuator: {actuator}. Control period {dt * 1e3:g} ms, {scenario.duration:g} s. "
            f"Tolerance {scenario.tol} rad. {_read_at(scenario.deadline)}; "
            "`bound` is a law's own settling-time "
            "bound where it has one, which holds only for the disturbance-free double integrator "
            "with an exact inertia model (so a disturbed run's settling time does not test it; "
            "for `fixed-time` it is Polyakov's conservative estimate); `saturated` is the time "
            "the rotors could not meet the command; `chattering` is the total variation of τ "
            "per second.",
            "",
            markdown_table(records),
            "",
            "Figures: [errors.png](errors.png), [torques.png](torques.png), "
            "[error_norms.png](error_norms.png).",
            "",
        ]
    )


def _read_at(deadline) -> str:
    """Where ``max|z1| at ts`` is read: the scenario law's ts, or each law's own."""
    if deadline is not None:
        return f"`max|z1| at ts` is read at t = {deadline:g} s for every law"
    return (
        "`max|z1| at ts` and `after ts` are read at each law's own ts (the scenario's law "
        "has none, so these columns do not compare like with like; — for a law "
        "without a ts)"
    )


RATE_COLUMNS = (("rate_hz", "rate (Hz)", "g"), *COLUMNS[1:])


def compare_rates(scenario, name: str, rates, out: Path, max_step=5e-4) -> list[dict]:
    """Run controller ``name`` at each control rate (Hz); the plant step stays ≤ ``max_step``."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    controller = controller_for(name, scenario)
    base = dataclasses.replace(scenario, controller=controller)
    results, records = {}, []
    for i, rate in enumerate(rates, 1):
        period = 1.0 / rate
        progress(i, len(rates), f"{name} at {rate:g} Hz")
        substeps = max(1, math.ceil(period / max_step - 1e-9))
        method = FixedStep(dt=period, substeps=substeps, tableau=scenario.method.tableau)
        res = dataclasses.replace(base, method=method).simulate(deadline=scenario.deadline)
        res.save(out / f"{folder_name(name)}-{rate:g}Hz")
        results[f"{rate:g} Hz"] = res
        rec = _record(name, controller, res)
        rec["rate_hz"] = float(rate)
        records.append(rec)
    from ..output.plots import plot_error_norms

    deadline = scenario.deadline
    save_figure(
        plot_error_norms(
            results,
            [deadline] if deadline else [],
            scenario.tol,
            title=f"{name}: max |z1| against control rate",
        ),
        out / "rate_error_norms",
    )
    keys = [k for k, _, _ in RATE_COLUMNS]
    atomic_write_text(out / "rates.csv", csv_text(records, keys))
    atomic_write_text(
        out / "rates.md",
        "\n".join(
            [
                f"# Control-rate sweep: {name}, {scenario.title or 'scenario'}",
                "",
                f"Plant integration step at most {max_step * 1e3:g} ms; torque held over each "
                "control period.",
                "",
                markdown_table(records, RATE_COLUMNS),
                "",
                "Figure: [rate_error_norms.png](rate_error_norms.png)",
                "",
            ]
        ),
    )
    return records


#: The files a run writes into its folder (:meth:`~prescribed.sim.result.SimResult.save`).
RUN_FILES = {"trajectory.csv", "metrics.json", "result.npz"}


def remove_stale_folders(out: Path, written: set[str]) -> list[str]:
    """Remove the per-controller subfolders of an earlier compare that this one will not write.

    A subfolder counts as one when its name is a controller kind, or
    ``<kind>-<rate>Hz``, and it holds nothing but the files of a run
    (:data:`RUN_FILES`, their temporaries). Anything else is left alone. Returns the
    names removed.
    """
    import re
    import shutil

    from ..control import CONTROLLERS
    from ..output.files import is_temporary_name

    kinds = "|".join(re.escape(k) for k in CONTROLLERS)
    pattern = re.compile(rf"(?:{kinds})(?:-[0-9.e+]+Hz)?")
    removed = []
    for entry in sorted(Path(out).iterdir()):
        if entry.name in written or entry.is_symlink() or not entry.is_dir():
            continue
        if not pattern.fullmatch(entry.name):
            continue
        files = list(entry.iterdir())
        if all(f.is_file() and (f.name in RUN_FILES or is_temporary_name(f.name)) for f in files):
            shutil.rmtree(entry)
            removed.append(entry.name)
    return removed


def compare_into(scenario, names, out, rates=None, source=None) -> dict:
    """``prescribed compare`` as a function: the tables, figures and runs, into ``out``.

    Without ``rates``, every controller of ``names`` flies ``scenario`` (:func:`compare`,
    ``comparison.md``); with ``rates`` (Hz), each controller flies it at every rate
    (:func:`compare_rates`, ``rates.md``, in a folder per controller when there are
    several). Subfolders of an earlier compare that this one will not write are
    removed first (:func:`remove_stale_folders`), and ``provenance.json`` records the
    code that ran (``source``: the scenario file, for its hash).

    Returns
    -------
    dict
        ``removed``: the folders removed; ``written``: the tables written (paths).
    """
    from ..control.registry import law_class
    from ..provenance import write_provenance
    from ..scenario.provenance import scenario_provenance

    out = Path(out)
    folders = [scenario.folder] if scenario.folder else []
    record = scenario_provenance(scenario, source, [law_class(n, folders) for n in names])
    written = {f"{name}-{rate:g}Hz" for name in names for rate in rates} if rates else set(names)
    out.mkdir(parents=True, exist_ok=True)
    removed, tables = remove_stale_folders(out, written), []
    if rates:  # several controllers: one folder each, so that no table overwrites another
        for name in names:
            where = out / folder_name(name) if len(names) > 1 else out
            compare_rates(scenario, name, rates, where)
            tables.append(where / "rates.md")
    else:
        compare(scenario, names, out)
        tables.append(out / "comparison.md")
    write_provenance(out, record)
    return {"removed": removed, "written": tables}
