"""Large initial attitudes on both plants: which laws converge, which meet their own singularity.

The paper's scenario (ts = 6 s, both readings of d) from random initial
states far from the reference, on the Euler plant (which stops at |θ| near
π/2 with ``gimbal_lock``) and on the quaternion plant (which never stops;
a law that computes with S(Θ) stops there with ``law_singular``). Two sets
of initial attitudes, the same states on both plants, body rates uniform in
±2 rad/s:

- ``so3``: uniform on SO(3) (Shoemake's method);
- ``pitch80``: φ, ψ uniform in ±1 rad and |θ| up to 80°.

Every law takes its documented defaults, the plant's inertia as its model
and ts = 6 s where it has one; ``converged`` means status ``ok`` and
max|z1| ≤ tol at ts (read at 6 s for every law). Errors are wrapped into
(−π, π] on the quaternion plant. Metrics only (no trajectories), so the
whole study is one batch per law.
"""

from __future__ import annotations

import dataclasses
import json
from pathlib import Path

import numpy as np

from prescribed import FixedStep, MetricSpec, PlantModel, Status
from prescribed.control.registry import BUILTIN
from prescribed.model.quaternion import euler_to_quaternion, uniform_quaternions
from prescribed.output.files import atomic_write_text, save_figure
from prescribed.output.text import progress
from prescribed.scenario import packaged_scenario
from prescribed.sim.metrics import M_AT_TS, M_PEAK
from prescribed.sim.simulate import pack, run_packed
from prescribed.study.compare import controller_for, csv_text, markdown_table

from .templates import fill, line

#: Initial-attitude sets, in order.
SETS = ("so3", "pitch80")
SET_TITLES = {"so3": "uniform on SO(3)", "pitch80": "|θ| ≤ 80°, |φ|, |ψ| ≤ 1 rad"}
READINGS = {"torque": "paper-ts6", "acceleration": "paper-ts6-accel"}
OUTCOMES = ("converged", "ok, not converged", "law_singular", "gimbal_lock", "diverged")
COLUMNS = (
    ("plant", "plant", None),
    ("set", "initial attitudes", None),
    ("reading", "d as", None),
    ("controller", "controller", None),
    ("converged", "converged by ts", ".1%"),
    ("ok", "ok", ".1%"),
    ("law_singular", "law_singular", ".1%"),
    ("gimbal_lock", "gimbal_lock", ".1%"),
    ("diverged", "diverged", ".1%"),
    ("median_error_at_ts", "median max\\|z1\\| at ts (rad)", ".2e"),
    ("p95_peak_torque", "p95 peak \\|τ\\| (N·m)", ".3g"),
)


def initial_states(which: str, runs: int, seed: int = 20261214) -> np.ndarray:
    """(q, ω) initial states, shape (runs, 7), of set ``which`` (see :data:`SETS`)."""
    rng = np.random.default_rng(np.random.SeedSequence(seed, spawn_key=(SETS.index(which),)))
    if which == "so3":
        q = uniform_quaternions(rng, runs)
    else:
        bound = np.array([1.0, np.deg2rad(80.0), 1.0])
        q = euler_to_quaternion(rng.uniform(-bound, bound, (runs, 3)))
    return np.column_stack([q, rng.uniform(-2.0, 2.0, (runs, 3))])


def default_laws() -> list[str]:
    """Every built-in kind but ``none``."""
    return [k for k in BUILTIN if k != "none"]


def _summary(result, tol):
    status = result.status
    at_ts = result.metrics[:, M_AT_TS]
    ok = status == int(Status.OK)
    converged = ok & (at_ts <= tol)
    finite = at_ts[ok & np.isfinite(at_ts)]
    peaks = result.metrics[ok, M_PEAK]
    return {
        "runs": int(status.size),
        "converged": float(np.mean(converged)),
        "ok": float(np.mean(ok)),
        "law_singular": float(np.mean(status == int(Status.LAW_SINGULAR))),
        "gimbal_lock": float(np.mean(status == int(Status.GIMBAL_LOCK))),
        "diverged": float(np.mean(status == int(Status.DIVERGED))),
        "median_error_at_ts": float(np.median(finite)) if finite.size else None,
        "p95_peak_torque": float(np.percentile(peaks, 95)) if peaks.size else None,
    }


def run_study(runs: int = 200, laws=None, duration: float = 10.0) -> list[dict]:
    """Simulate every (plant, set, reading, law); one record per combination.

    Parameters
    ----------
    runs : int
        Initial states per set.
    laws : list of str, optional
        Kinds (default :func:`default_laws`).
    duration : float
        Length of each run, s (≥ ts = 6 s).
    """
    from prescribed.scenario.schema import load_scenario

    laws = default_laws() if laws is None else list(laws)
    states = {which: initial_states(which, runs) for which in SETS}
    method = FixedStep(dt=1e-3, record_every=0)
    records = []
    jobs = [(m, r, law) for m in PlantModel for r in READINGS for law in laws]
    for i, (model, reading, law) in enumerate(jobs, 1):
        progress(i, len(jobs), f"{model.value} plant, d as {reading}: {law}")
        base = load_scenario(packaged_scenario(READINGS[reading]))
        sc = dataclasses.replace(
            base, plant=dataclasses.replace(base.plant, model=model), duration=duration
        )
        controller = controller_for(law, sc)
        spec = MetricSpec(tol=sc.tol, deadline=sc.deadline)
        for which in SETS:
            batch = pack(
                sc.plant,
                controller,
                sc.reference,
                sc.disturbance,
                states[which],
                spec,
                sc.actuator,
                sc.sensors,
            )
            rec = {"plant": model.value, "set": which, "reading": reading, "controller": law}
            rec.update(_summary(run_packed(batch, duration, method), sc.tol))
            records.append(rec)
    return records


def plot_outcomes(records, plant: str, reading: str):
    """Stacked bars of the outcome shares per law, one panel per set of initial attitudes."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(
        1, len(SETS), sharey=True, figsize=(10.0, 4.2), constrained_layout=True
    )
    colours = ("tab:green", "tab:olive", "tab:orange", "tab:purple", "tab:red")
    for ax, which in zip(axes, SETS, strict=True):
        rows = [
            r for r in records if (r["plant"], r["reading"], r["set"]) == (plant, reading, which)
        ]
        names = [r["controller"] for r in rows]
        shares = np.array(
            [
                [
                    r["converged"],
                    r["ok"] - r["converged"],
                    r["law_singular"],
                    r["gimbal_lock"],
                    r["diverged"],
                ]
                for r in rows
            ]
        )
        left = np.zeros(len(rows))
        for j, label in enumerate(OUTCOMES):
            ax.barh(names, shares[:, j], left=left, color=colours[j], label=label)
            left += shares[:, j]
        ax.set_title(SET_TITLES[which], fontsize=10)
        ax.set_xlim(0, 1)
        ax.set_xlabel("share of runs")
        ax.invert_yaxis()
    axes[0].legend(fontsize=7, loc="lower left")
    fig.suptitle(f"{plant} plant, d as {reading}: outcome from large initial attitudes")
    return fig


def _panels():
    """(plant, reading) of each outcome figure, in order."""
    return [(model.value, reading) for model in PlantModel for reading in READINGS]


def figure_names() -> list[str]:
    """The outcome figures' names (no suffix), one per (plant, reading), as
    :func:`write_study` writes them."""
    return [f"outcomes_{model}_{reading}" for model, reading in _panels()]


def write_study(out: Path, runs: int = 200, laws=None) -> list[dict]:
    """Run :func:`run_study` and write large_angles.md, .csv, .json and the figures to ``out``."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    records = run_study(runs, laws)
    keys = [k for k, _, _ in COLUMNS] + ["runs"]
    atomic_write_text(out / "large_angles.csv", csv_text(records, keys))
    atomic_write_text(out / "large_angles.json", json.dumps(records, indent=2) + "\n")
    figures = figure_names()
    for (model, reading), name in zip(_panels(), figures, strict=True):
        save_figure(plot_outcomes(records, model, reading), out / name)
    atomic_write_text(out / "large_angles.md", render(records, runs, figures))
    return records


def findings(records) -> list[str]:
    """Sentences computed from the records: what each plant does with large angles."""
    lines = []
    for which in SETS:
        for reading in READINGS:

            def rows(plant, which=which, reading=reading):
                return {
                    r["controller"]: r
                    for r in records
                    if (r["plant"], r["set"], r["reading"]) == (plant, which, reading)
                }

            euler, quat = rows("euler"), rows("quaternion")
            locked = sorted(
                (n for n, r in euler.items() if r["gimbal_lock"] > 0),
                key=lambda n: -euler[n]["gimbal_lock"],
            )
            singular = sorted(
                (n for n, r in quat.items() if r["law_singular"] > 0),
                key=lambda n: -quat[n]["law_singular"],
            )
            converged = [n for n, r in quat.items() if r["converged"] == 1.0]

            def shares(table, names, key):
                return ", ".join(
                    line(
                        "large_angles",
                        "share",
                        law=n,
                        runs=str(table[n]["runs"]),
                        count=str(round(table[n][key] * table[n]["runs"])),
                    )
                    for n in names
                ) or line("large_angles", "no_share")

            laws = ", ".join(line("large_angles", "law", law=n) for n in converged)
            lines.append(
                line(
                    "large_angles",
                    "finding",
                    set=SET_TITLES[which],
                    reading=reading,
                    locked=shares(euler, locked, "gimbal_lock"),
                    singular=shares(quat, singular, "law_singular"),
                    converged=laws or line("large_angles", "no_law"),
                )
            )
    return lines


def render(records, runs: int, figures) -> str:
    """large_angles.md (``templates/large_angles.md`` filled in); ``figures`` as
    :func:`figure_names`."""
    return fill(
        "large_angles.md",
        runs=str(runs),
        findings="\n".join(findings(records)),
        table=markdown_table(records, COLUMNS),
        figures=", ".join(line("large_angles", "figure_link", name=f) for f in figures),
    )
