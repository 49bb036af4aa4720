"""``prescribed reproduce``: the seed paper's Section IV, run as printed and checked.

Runs the four shipped scenarios (ts = 6 s and 12 s; d read as a torque, as
eq. (1) prints it, and as an angular acceleration), writes Figs. 2-7 for each
reading, and a summary stating what holds and what does not, with numbers.
Cross-checks: the corrected after-ts law, the disturbance-free case, an
adaptive continuous-time solve, and the control period.
"""

from __future__ import annotations

import dataclasses
import json
from pathlib import Path

import numpy as np

from prescribed import NO_DISTURBANCE, Adaptive, AfterTs, FixedStep, RotorParams
from prescribed.output.files import atomic_write_text, save_figure
from prescribed.output.text import format_value, progress
from prescribed.scenario import load_scenario, packaged_scenario

from . import keeps_claim
from .cases import case_figures, case_record, case_table
from .templates import fill, line

MAIN_CASES = (
    ("paper-ts6", "torque"),
    ("paper-ts12", "torque"),
    ("paper-ts6-accel", "acceleration"),
    ("paper-ts12-accel", "acceleration"),
)
SAMPLING_PERIODS = (2e-3, 1e-3, 5e-4, 1e-4)


def _sentence(rec, tol):
    """The one-line account of a main case (``summary.json``'s ``sentences``)."""
    reading = (
        line("sentence", "disturbed", enters=rec["enters"])
        if rec["disturbance"] == "paper"
        else line("sentence", "undisturbed")
    )
    head = line("sentence", "head", ts=f"{rec['ts']:g}", reading=reading)
    before = line(
        "sentence",
        "before",
        peak_error=f"{rec['peak_error_before_ts']:.3g}",
        peak_torque=f"{rec['peak_torque_before_ts']:.3g}",
    )
    if rec["status"] != "ok":
        return line(
            "sentence",
            "stopped",
            head=head,
            before=before,
            status=rec["status"],
            end_time=f"{rec['end_time']:.3f}",
        )
    at_ts, steady = rec["error_at_ts"], rec["steady_error"]
    meets = at_ts is not None and at_ts <= tol
    stays = steady is not None and steady <= tol
    return line(
        "sentence",
        "ran",
        head=head,
        before=before,
        tol=str(tol),
        at_ts=f"{at_ts:.2g}",
        steady=f"{steady:.3g}",
        peak=f"{rec['peak_torque']:.3g}",
        verdict="meets" if meets else "misses",
        stays="stays within" if stays else "leaves",
    )


def reproduce(out: Path, adaptive: bool = True, tradeoff: bool = True) -> dict:
    """Run the Section IV study and write figures, ``summary.md`` and ``summary.json``.

    Parameters
    ----------
    out : Path
        Output folder (created).
    adaptive : bool
        Also solve each case with the adaptive continuous-time method.
    tradeoff : bool
        Also run the noise trade-off study (:mod:`prescribed.reproduction.tradeoff`).

    Returns
    -------
    dict
        The content of ``summary.json``.
    """
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    scenarios = {name: load_scenario(packaged_scenario(name)) for name, _ in MAIN_CASES}
    total = len(MAIN_CASES) * (2 + int(adaptive)) + 2 * len(SAMPLING_PERIODS) + 2 + 7 + tradeoff
    counter = iter(range(1, total + 1))

    def announce(label):
        progress(next(counter), total, label)

    main, variants, nominal, cross, sampling = [], [], [], [], []
    figures = {}
    results = {}
    for name, reading in MAIN_CASES:
        sc = scenarios[name]
        announce(f"{name} (as printed, RK4 at {1 / sc.method.dt:g} Hz)")
        res = sc.simulate()
        results[name] = res
        main.append(case_record(name, sc, res, "rk4"))
        res.save(out / "runs" / name)
        atomic_write_text(
            out / "runs" / name / "scenario.toml",
            packaged_scenario(name).read_text(encoding="utf-8"),
        )
        folder = out / f"{reading}-reading"
        folder.mkdir(exist_ok=True)
        first = 2 if sc.controller.ts == 6.0 else 5
        figures.setdefault(reading, []).extend(case_figures(folder, name, sc, res, first))

        announce(f"{name} (corrected after-ts law)")
        corrected = dataclasses.replace(
            sc, controller=dataclasses.replace(sc.controller, after_ts=AfterTs.CORRECTED)
        )
        variants.append(case_record(f"{name} corrected", corrected, corrected.simulate(), "rk4"))

        if adaptive:
            announce(f"{name} (adaptive continuous-time solve)")
            ad = Adaptive(dt=sc.method.dt)
            rec = case_record(f"{name} adaptive", sc, sc.simulate(method=ad), "adaptive")
            rec["solver"] = (
                f"{ad.solver} rtol={ad.rtol:g} atol={ad.atol:g} guard={ad.switch_guard:g} s"
            )
            cross.append(rec)
        if sc.controller.ts == 6.0:
            for dt in SAMPLING_PERIODS:
                announce(f"{name} at dt = {dt:g} s")
                fine = dataclasses.replace(sc, method=FixedStep(dt=dt))
                sampling.append(case_record(f"{name} dt={dt:g}", fine, fine.simulate(), "rk4"))
    for name in ("paper-ts6", "paper-ts12"):
        announce(f"{name} without disturbance")
        sc = dataclasses.replace(scenarios[name], disturbance=NO_DISTURBANCE)
        nominal.append(case_record(f"{name} no disturbance", sc, sc.simulate(), "rk4"))

    section = keeps_claim.run(out, scenarios, MAIN_CASES, announce, run_tradeoff=tradeoff)

    import matplotlib

    matplotlib.use("Agg")

    from prescribed.output.plots import plot_error_norms

    tol = scenarios["paper-ts6"].tol
    fig = plot_error_norms(
        {f"{n} (d as {r})": results[n] for n, r in MAIN_CASES},
        [6.0, 12.0],
        tol,
        title="max |z1| on a log scale, all four cases (RK4, 1 kHz)",
    )
    save_figure(fig, out / "error_norms")

    summary = {
        "tolerance": tol,
        "main": main,
        "corrected_after_ts": variants,
        "no_disturbance": nominal,
        "adaptive": cross,
        "sampling": sampling,
        "figures": figures,
        "sentences": {rec["case"]: _sentence(rec, tol) for rec in main},
        "keeps_claim": section,
    }
    atomic_write_text(out / "summary.json", json.dumps(summary, indent=2) + "\n")
    atomic_write_text(out / "summary.md", render_markdown(summary))
    return summary


def render_markdown(summary: dict) -> str:
    """The human-readable reproduction report (``templates/summary.md`` filled in)."""
    tol = summary["tolerance"]
    rotors = RotorParams()
    roll_max = rotors.lift_coefficient * rotors.arm_length * rotors.speed_max**2
    yaw_max = 2 * rotors.drag_coefficient * rotors.speed_max**2
    by_case = {rec["case"]: rec for rec in summary["main"]}
    keeps = keeps_claim.render(summary["keeps_claim"]) + "\n" if "keeps_claim" in summary else ""
    adaptive = ""
    if summary["adaptive"]:
        adaptive = (
            line("section", "adaptive", solver=summary["adaptive"][0]["solver"])
            + "\n\n"
            + case_table(summary["adaptive"])
            + "\n\n"
        )
    figures = [
        line(
            "section",
            "figures",
            reading=reading,
            links=", ".join(f"[{Path(n).name}]({n})" for n in names),
        )
        for reading, names in summary["figures"].items()
    ]
    return fill(
        "summary.md",
        tolerance=str(tol),
        happened="\n".join(f"- {s}" for s in summary["sentences"].values()),
        main_table=case_table(summary["main"]),
        verdicts="\n".join(_verdicts(summary, by_case, tol, roll_max, yaw_max)),
        keeps_claim=keeps,
        no_disturbance_table=case_table(summary["no_disturbance"]),
        corrected_table=case_table(summary["corrected_after_ts"]),
        adaptive=adaptive,
        sampling_table=case_table(summary["sampling"]),
        eta2_over_ts=f"{2.32 / 6:.2f}",
        d_over_j=f"{0.5 / 0.039:.1f}",
        peak_scaling=_peak_scaling(summary["sampling"]),
        figures="\n".join(figures),
    )


def _peak_scaling(records) -> str:
    """Fit peak |τ| ∝ dt^p over the acceleration-reading control-period cases."""
    pts = [
        (r["dt"], r["peak_torque"])
        for r in records
        if r["enters"] == "acceleration" and r["status"] == "ok"
    ]
    if len(pts) < 2:
        return ""
    dt, peak = np.log(np.array(pts)).T
    slope = np.polyfit(dt, peak, 1)[0]
    return line(
        "section",
        "peak_scaling",
        periods=", ".join(f"{np.exp(v) * 1e3:g}" for v in dt),
        slope=f"{slope:.2f}",
        asymptotic=f"{records[0]['eta1'] - 2:.2f}",
    )


def _at_ts(rec):
    if rec["error_at_ts"] is None:
        return line("verdict", "at_ts_missed", end_time=f"{rec['end_time']:.3f}")
    return line("verdict", "at_ts_reached", value=f"{rec['error_at_ts']:.2e}")


def _verdicts(summary, by_case, tol, roll_max, yaw_max):
    out = []
    for name, reading in MAIN_CASES:
        rec = by_case[name]
        ok = rec["status"] == "ok" and rec["error_at_ts"] is not None and rec["error_at_ts"] <= tol
        out.append(
            line(
                "verdict",
                "convergence",
                ts=f"{rec['ts']:g}",
                reading=reading,
                holds="holds" if ok else "does not hold",
                status=rec["status"],
                at_ts=_at_ts(rec),
            )
        )
        if rec["status"] == "ok":
            steady_ok = rec["steady_error"] is not None and rec["steady_error"] <= tol
            out.append(
                line(
                    "verdict",
                    "staying",
                    holds="holds" if steady_ok else "does not hold",
                    steady=format_value(rec["steady_error"]),
                )
            )
    for rec in summary["adaptive"]:
        out.append(
            line(
                "verdict",
                "continuous",
                case=rec["case"],
                status=rec["status"],
                at_ts=_at_ts(rec),
                peak=format_value(rec["peak_torque"]),
            )
        )
    peaks = [rec["peak_torque"] for rec in summary["main"] if rec["status"] == "ok"]
    if peaks:
        out.append(
            line(
                "verdict",
                "torque",
                peak=f"{max(peaks):.3g}",
                roll_max=f"{roll_max:.2f}",
                yaw_max=f"{yaw_max:.2f}",
            )
        )
    out.append(line("verdict", "monte_carlo"))
    return out
