"""What prescribed time costs under sensor noise: error at ts against peak torque.

Each law runs the seed paper's Section IV (ts = 6 s, both readings of d, 1 kHz
RK4, ideal actuator) with white sensor noise σ_Θ on the attitude and
σ_ω = 10 σ_Θ on the body rates, for σ_Θ from 0 to 1e-2 rad, several noise
realisations per level (runs differ only in their noise stream). The laws:
the paper's, the prescribed-, predefined- and fixed-time laws, sliding mode,
each of them and backstepping with the pt-observer's ESO attached, the
pt-observer itself, and backstepping + ESO with pt-observer's final gain from
t = 0 (the asymptotic law that meets the same tolerance).

Per (law, reading, σ): the worst over realisations of max|z1| at ts, of
max|z1| over [ts, end] and of the peak torque.
"""

from __future__ import annotations

import dataclasses
import json
from pathlib import Path

import numpy as np

from prescribed import FixedStep, Sensors
from prescribed.output.files import atomic_write_text, save_figure
from prescribed.output.text import progress
from prescribed.scenario import load_scenario, packaged_scenario
from prescribed.study.compare import controller_for, csv_text, markdown_table

from .templates import fill, line

#: Attitude noise levels σ_Θ (rad); the rate noise is 10 σ_Θ (rad/s).
NOISE_LEVELS = (0.0, 1e-4, 3e-4, 1e-3, 3e-3, 1e-2)
RATE_PER_ATTITUDE_NOISE = 10.0
#: The laws, as ``(label, kind, changes)``; observers use pt-observer's settings.
LAWS = (
    ("paper-ppt", "paper-ppt", {}),
    ("pt-scaling", "pt-scaling", {}),
    ("predefined-time", "predefined-time", {}),
    ("fixed-time", "fixed-time", {}),
    ("smc", "smc", {}),
    ("pt-observer", "pt-observer", {}),
    ("paper-ppt+eso", "paper-ppt+eso", {}),
    ("pt-scaling+eso", "pt-scaling+eso", {}),
    ("predefined-time+eso", "predefined-time+eso", {}),
    ("fixed-time+eso", "fixed-time+eso", {}),
    ("smc+eso", "smc+eso", {}),
    ("backstepping+eso", "backstepping+eso", {}),
    ("backstepping+eso (c = 41)", "backstepping+eso", {"c1": 41.0, "c2": 41.0}),
)
READINGS = (("torque", "paper-ts6"), ("acceleration", "paper-ts6-accel"))
#: The figures :func:`figures` writes, as file names.
FIGURES = ("error_vs_noise.png", "pareto.png")
#: The table of :func:`markdown`: (key, title, format).
COLUMNS = (
    ("law", "law", None),
    ("reading", "d as", None),
    ("status", "status", None),
    ("error_at_ts", "max\\|z1\\| at ts (rad)", ".2e"),
    ("error_after_ts", "max\\|z1\\| after ts (rad)", ".2e"),
    ("peak_torque", "peak \\|τ\\| (N·m)", ".3g"),
    ("largest", "largest σ_Θ with max\\|z1\\| ≤ 1e-3 at and after ts", None),
)


def _observer_settings():
    from prescribed.control.pt_observer import PTObserver

    law = PTObserver()
    return {"observer_order": law.observer_order, "observer_bandwidth": law.observer_bandwidth}


def tradeoff_laws(scenario):
    """``{label: law}`` for one scenario (the law's models follow the scenario's vehicle)."""
    same_observer = _observer_settings()
    laws = {}
    for label, kind, changes in LAWS:
        law = controller_for(kind, scenario)
        extra = dict(changes)
        if kind.endswith("+eso"):
            extra.update(same_observer)
        laws[label] = dataclasses.replace(law, **extra) if extra else law
    return laws


def run_tradeoff(realisations: int = 4, levels=NOISE_LEVELS, scenario_path=None) -> list[dict]:
    """Simulate every law, reading and noise level; one record per (law, reading, σ_Θ).

    Parameters
    ----------
    realisations : int
        Noise streams per level (the runs of one batch).
    levels : sequence of float
        σ_Θ in rad.
    scenario_path : callable, optional
        Maps a packaged scenario name to its path (default: the packaged files).
    """
    path_of = scenario_path or packaged_scenario
    records = []
    total = len(READINGS) * len(LAWS)
    step = 0
    for reading, name in READINGS:
        base = load_scenario(path_of(name))
        base = dataclasses.replace(base, method=FixedStep(dt=base.method.dt, record_every=0))
        initial = np.tile(base.initial, (realisations, 1))
        for label, law in tradeoff_laws(base).items():
            step += 1
            progress(step, total, f"trade-off: {label}, d as {reading}")
            for sigma in levels:
                sensors = Sensors(
                    attitude_noise=sigma, rate_noise=RATE_PER_ATTITUDE_NOISE * sigma, seed=1
                )
                sc = dataclasses.replace(base, controller=law, sensors=sensors)
                frame = sc.simulate(initial=initial, deadline=6.0).metrics_frame()
                records.append(_record(label, reading, sigma, frame))
    return records


def _worst(values):
    values = np.asarray(values, dtype=float)
    return None if np.isnan(values).any() or values.size == 0 else float(values.max())


def _record(label, reading, sigma, frame):
    statuses = frame["status"].value_counts().to_dict()
    ok = bool((frame["status"] == "ok").all())
    return {
        "law": label,
        "reading": reading,
        "attitude_noise": sigma,
        "rate_noise": RATE_PER_ATTITUDE_NOISE * sigma,
        "statuses": {str(k): int(v) for k, v in statuses.items()},
        "all_ok": ok,
        "error_at_ts": _worst(frame["error_at_ts"]) if ok else None,
        "error_after_ts": _worst(frame["error_after_ts"]) if ok else None,
        "peak_torque": _worst(frame["peak_torque"]) if ok else None,
    }


def converged_by_ts(rec, tol: float) -> bool:
    """Every realisation ended ``ok`` with max|z1| ≤ tol at ts and over [ts, end]."""
    return bool(
        rec["all_ok"]
        and rec["error_at_ts"] is not None
        and rec["error_at_ts"] <= tol
        and rec["error_after_ts"] <= tol
    )


def status_counts(statuses: dict) -> str:
    """``{status: runs}`` as "gimbal_lock 3, ok 1"."""
    return ", ".join(
        line("tradeoff", "status_count", status=k, count=str(v)) for k, v in statuses.items()
    )


def markdown(records, sigma: float = 1e-3) -> str:
    """The table at one noise level: per law and reading, error at and after ts, peak torque."""
    rows = []
    for rec in (r for r in records if r["attitude_noise"] == sigma):
        same = [r for r in records if r["law"] == rec["law"] and r["reading"] == rec["reading"]]
        kept = [r["attitude_noise"] for r in same if converged_by_ts(r, 1e-3)]
        status = "ok" if rec["all_ok"] else status_counts(rec["statuses"])
        largest = _sigma_text(max(kept)) if kept else line("tradeoff", "none")
        rows.append({**rec, "status": status, "largest": largest})
    return markdown_table(rows, COLUMNS)


def _sigma_text(sigma: float) -> str:
    return line("tradeoff", "noise_free_only") if sigma == 0.0 else f"{sigma:g}"


def figures(records, out: Path) -> list[str]:
    """error_vs_noise.png (error at ts against σ_Θ) and pareto.png (peak torque against error
    after ts at σ_Θ = 1e-3 rad), one panel per reading; returns the file names."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    labels = list(dict.fromkeys(r["law"] for r in records))
    colours = {label: plt.cm.tab20(i % 20) for i, label in enumerate(labels)}
    fig, axes = plt.subplots(1, 2, figsize=(11, 4.4), sharey=True, constrained_layout=True)
    for ax, (reading, _) in zip(axes, READINGS, strict=True):
        for label in labels:
            rows = [r for r in records if r["law"] == label and r["reading"] == reading]
            sigma = [max(r["attitude_noise"], 3e-5) for r in rows]
            error = [r["error_at_ts"] if r["error_at_ts"] is not None else np.nan for r in rows]
            style = "-" if "+eso" in label or label == "pt-observer" else "--"
            ax.plot(sigma, error, style, marker="o", ms=3, color=colours[label], label=label)
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.axhline(1e-3, color="0.4", ls=":", lw=0.9)
        ax.set_title(f"d as {reading} (σ_Θ = 0 drawn at 3e-5)")
        ax.set_xlabel("σ_Θ (rad); σ_ω = 10 σ_Θ (rad/s)")
        ax.grid(True, which="both", alpha=0.3)
    axes[0].set_ylabel("max|z1| at ts, worst realisation (rad)")
    axes[1].legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.02, 1.0))
    save_figure(fig, out / Path(FIGURES[0]).stem)

    fig, axes = plt.subplots(1, 2, figsize=(11, 4.4), constrained_layout=True)
    for ax, (reading, _) in zip(axes, READINGS, strict=True):
        for rec in (r for r in records if r["reading"] == reading and r["attitude_noise"] == 1e-3):
            if rec["error_after_ts"] is None:
                continue
            ax.scatter(
                rec["peak_torque"],
                rec["error_after_ts"],
                color=colours[rec["law"]],
                marker="o" if "+eso" in rec["law"] or rec["law"] == "pt-observer" else "s",
                s=28,
                label=rec["law"],
            )
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.axhline(1e-3, color="0.4", ls=":", lw=0.9)
        ax.set_title(f"d as {reading}, σ_Θ = 1e-3 rad, σ_ω = 1e-2 rad/s", fontsize=10)
        ax.set_xlabel("peak |τ| (N·m)")
        ax.set_ylabel("max|z1| over [ts, end] (rad)")
        ax.grid(True, which="both", alpha=0.3)
        ax.legend(fontsize=6, loc="upper right")
    fig.suptitle("every realisation ended ok: laws that did not are left out", fontsize=8)
    save_figure(fig, out / Path(FIGURES[1]).stem)
    return list(FIGURES)


def write_tradeoff(out, realisations: int = 4) -> list[dict]:
    """Run the study; write tradeoff.json, tradeoff.csv, tradeoff.md and the figures."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    records = run_tradeoff(realisations)
    atomic_write_text(out / "tradeoff.json", json.dumps(records, indent=2) + "\n")
    keys = [
        "law",
        "reading",
        "attitude_noise",
        "rate_noise",
        "all_ok",
        "error_at_ts",
        "error_after_ts",
        "peak_torque",
    ]
    atomic_write_text(out / "tradeoff.csv", csv_text(records, keys))
    atomic_write_text(out / "tradeoff.md", render(records, figures(records, out)))
    return records


def render(records, names=FIGURES) -> str:
    """tradeoff.md (``templates/tradeoff.md`` filled in): the study as this module's docstring
    describes it, the tables without noise and at σ_Θ = 1e-3 rad, links to the figures
    ``names``."""
    return fill(
        "tradeoff.md",
        about=__doc__.split("\n\n", 1)[1].strip(),
        without_noise=markdown(records, 0.0),
        with_noise=markdown(records),
        figures=", ".join(line("tradeoff", "figure_link", name=n) for n in names),
    )


__all__ = [
    "LAWS",
    "NOISE_LEVELS",
    "converged_by_ts",
    "render",
    "run_tradeoff",
    "status_counts",
    "tradeoff_laws",
    "write_tradeoff",
]
