"""The reproduction report's section "A law that keeps the claim": pt-observer on Section IV.

The four Section IV cases run with the paper's law replaced by
:class:`~prescribed.PTObserver` (only the controller changes), with Figs. 2-7
for it; then its documented targets, each measured and marked met or missed:
sensor noise, the inertia model 15 % off, motors with a 1 ms delay; and the
noise trade-off of :mod:`.tradeoff`.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from prescribed import Plant, PTObserver, Sensors
from prescribed.output.text import format_value
from prescribed.scenario import load_scenario, packaged_scenario
from prescribed.study.compare import markdown_table

from . import tradeoff
from .cases import case_figures, case_record, case_table
from .templates import fill, line

#: Sensor noise of the noise target: σ_Θ (rad), σ_ω (rad/s).
NOISE = (1e-3, 1e-2)
#: Plant inertia over the law's model, for the inertia-error targets.
INERTIA_SCALES = (0.85, 1.15)
#: The targets' table: (key, title, None); its cells are written by :func:`_cells`.
TARGET_COLUMNS = (
    ("case", "case", None),
    ("status", "status", None),
    ("error_at_ts", "max\\|z1\\| at ts (rad)", None),
    ("error_after_ts", "max\\|z1\\| over [ts, end] (rad)", None),
    ("peak_torque", "peak \\|τ\\| (N·m)", None),
    ("saturation_time", "saturated (s)", None),
    ("target_error", "target error", None),
    ("target_torque", "target torque", None),
    ("met", "verdict", None),
)


def _law(scenario):
    return PTObserver(ts=scenario.controller.ts, inertia=scenario.plant.inertia)


def run(out, scenarios, cases, announce, run_tradeoff: bool = True) -> dict:
    """Run the section's cases; write its figures under ``out/pt-observer``.

    Parameters
    ----------
    out : Path
        The report's folder.
    scenarios : dict
        The loaded Section IV scenarios by name.
    cases : sequence of (name, reading)
        The Section IV cases.
    announce : callable
        Progress, one call per case.
    run_tradeoff : bool
        Also run the noise trade-off (:func:`.tradeoff.write_tradeoff`).
    """
    main, targets, figures = [], [], {}
    for name, reading in cases:
        sc = dataclasses.replace(scenarios[name], controller=_law(scenarios[name]))
        announce(f"{name} with pt-observer")
        res = sc.simulate()
        rec = case_record(f"{name} pt-observer", sc, res, "rk4")
        main.append(rec)
        folder = out / "pt-observer" / f"{reading}-reading"
        folder.mkdir(parents=True, exist_ok=True)
        first = 2 if sc.controller.ts == 6.0 else 5
        figures.setdefault(reading, []).extend(case_figures(folder, name, sc, res, first))
        if reading == "torque":
            targets.append(
                _target(line("keeps_claim", "target_as_printed", case=name), rec, 1e-5, 1.0)
            )
    for name, reading in cases:
        if reading != "torque":
            continue
        base = scenarios[name]
        law = _law(base)
        announce(f"{name} with pt-observer, noise and inertia error")
        noisy = dataclasses.replace(
            base,
            controller=law,
            sensors=Sensors(attitude_noise=NOISE[0], rate_noise=NOISE[1], seed=1),
        )
        label = line(
            "keeps_claim",
            "target_noise",
            case=name,
            attitude_noise=f"{NOISE[0]:g}",
            rate_noise=f"{NOISE[1]:g}",
        )
        targets.append(_target(label, case_record(name, noisy, noisy.simulate(), "rk4"), 1e-3, 2.0))
        for scale in INERTIA_SCALES:
            plant = Plant(np.diag(base.plant.inertia) * scale, base.plant.gimbal_margin)
            off = dataclasses.replace(base, controller=law, plant=plant)
            label = line("keeps_claim", "target_inertia", case=name, scale=f"{scale:g}")
            targets.append(
                _target(label, case_record(name, off, off.simulate(), "rk4"), 1e-4, None)
            )
    rotors = load_scenario(packaged_scenario("pt-observer-ts6-rotors"))
    announce("pt-observer with rotors and a 1 ms delay")
    rec = case_record("rotors", rotors, rotors.simulate(), "rk4")
    targets.append(_target(line("keeps_claim", "target_rotors"), rec, 1e-2, None, saturation=True))
    blind = dataclasses.replace(
        rotors, controller=dataclasses.replace(rotors.controller, observer_lag=0.0)
    )
    rec = case_record("rotors, lag unknown", blind, blind.simulate(), "rk4")
    targets.append(_target(line("keeps_claim", "target_blind"), rec, 1e-2, None, saturation=True))
    records = None
    if run_tradeoff:
        announce("the noise trade-off (13 laws × 2 readings × 6 noise levels)")
        records = tradeoff.write_tradeoff(out / "tradeoff")
    return {"main": main, "targets": targets, "figures": figures, "tradeoff": records}


def _target(case, rec, tol, torque, saturation=False):
    at, after = rec["error_at_ts"], rec["error_after_ts"]
    met = rec["status"] == "ok" and at is not None and at <= tol and after <= tol
    if torque is not None:
        met = met and rec["peak_torque"] <= torque
    if saturation:
        met = met and rec["saturation_time"] == 0.0
    return {
        "case": case,
        "status": rec["status"],
        "error_at_ts": at,
        "error_after_ts": after,
        "peak_torque": rec["peak_torque"],
        "saturation_time": rec["saturation_time"],
        "target_error": tol,
        "target_torque": torque,
        "met": bool(met),
    }


def _cells(t):
    """A target's row of the targets' table, each cell formatted."""

    def at_most(value):
        return "—" if value is None else line("keeps_claim", "at_most", value=f"{value:g}")

    return {
        "case": t["case"],
        "status": line("keeps_claim", "status_cell", status=t["status"]),
        "error_at_ts": format_value(t["error_at_ts"], ".2e"),
        "error_after_ts": format_value(t["error_after_ts"], ".2e"),
        "peak_torque": format_value(t["peak_torque"], ".3g"),
        "saturation_time": format_value(t["saturation_time"], ".3g"),
        "target_error": at_most(t["target_error"]),
        "target_torque": at_most(t["target_torque"]),
        "met": line("keeps_claim", "met" if t["met"] else "missed"),
    }


def _find(records, law, reading, sigma):
    for rec in records:
        if rec["law"] == law and rec["reading"] == reading and rec["attitude_noise"] == sigma:
            return rec
    raise KeyError((law, reading, sigma))


def _versus(rec, other, key, lower, higher, unit):
    """``lower`` or ``higher`` as ``rec[key]`` is below or above ``other[key]``, with both."""
    return line(
        "keeps_claim",
        "versus",
        word=lower if rec[key] < other[key] else higher,
        value=format_value(rec[key], ".2g"),
        other=format_value(other[key], ".2g"),
        unit=unit,
    )


def _unbounded(records, law):
    """One clause on a law with an unbounded gain, d as a torque."""
    clean = _find(records, law, "torque", 0.0)
    if not tradeoff.converged_by_ts(clean, 1e-3):
        after = clean["error_after_ts"]
        why = (
            line("keeps_claim", "after_ts", error=format_value(after, ".2g"))
            if after is not None
            else tradeoff.status_counts(clean["statuses"])
        )
        return line("keeps_claim", "never_clean", law=law, why=why)
    sigma = _first_failure(records, law, "torque")
    if sigma is None:
        return line("keeps_claim", "every_level", law=law)
    lost = _find(records, law, "torque", sigma)
    how = (
        line(
            "keeps_claim",
            "lost_how",
            peak=format_value(lost["peak_torque"], ".2g"),
            error=format_value(lost["error_after_ts"], ".2g"),
        )
        if lost["all_ok"]
        else tradeoff.status_counts(lost["statuses"])
    )
    return line(
        "keeps_claim",
        "lost_from",
        law=law,
        sigma=f"{sigma:g}",
        how=how,
        clean=format_value(clean["error_after_ts"], ".2g"),
    )


def _first_failure(records, law, reading, tol=1e-3):
    """The smallest σ_Θ at which the law no longer converges by ts and stays (None: never)."""
    for sigma in tradeoff.NOISE_LEVELS:
        if not tradeoff.converged_by_ts(_find(records, law, reading, sigma), tol):
            return sigma
    return None


def answer(records) -> list[str]:
    """The findings of the trade-off, as sentences with their numbers (d as a torque)."""

    def pick(law, sigma=0.0):
        return _find(records, law, "torque", sigma)

    def fig(rec, key):
        return format_value(rec[key], ".2g")

    pt, bs, bs41 = pick("pt-observer"), pick("backstepping+eso"), pick("backstepping+eso (c = 41)")
    ft, pd = pick("fixed-time+eso"), pick("predefined-time+eso")
    noisy = [r for r in records if r["reading"] == "torque" and r["attitude_noise"] == 1e-3]
    kept = [r["law"] for r in noisy if tradeoff.converged_by_ts(r, 1e-3)]
    lost = [r["law"] for r in noisy if not tradeoff.converged_by_ts(r, 1e-3)]
    after = [r["error_after_ts"] for r in noisy if r["law"] in kept]
    unbounded = [
        _unbounded(records, law)
        for law in ("paper-ppt", "pt-scaling", "paper-ppt+eso", "pt-scaling+eso")
    ]
    worst = tradeoff.NOISE_LEVELS[-1]
    pt_noise, ft_noise = pick("pt-observer", worst), pick("fixed-time+eso", worst)
    return [
        line(
            "keeps_claim",
            "kept_under_noise",
            kept=", ".join(kept),
            lost=", ".join(lost),
            low=f"{min(after):.2g}",
            high=f"{max(after):.2g}",
        ),
        line("keeps_claim", "unbounded_gains", clauses="; ".join(unbounded)),
        line(
            "keeps_claim",
            "without_noise",
            pt_at=fig(pt, "error_at_ts"),
            pt_after=fig(pt, "error_after_ts"),
            pt_peak=fig(pt, "peak_torque"),
            bs_after=fig(bs, "error_after_ts"),
            bs_peak=fig(bs, "peak_torque"),
            bs41_after=fig(bs41, "error_after_ts"),
            bs41_peak=fig(bs41, "peak_torque"),
            ft_error=_versus(
                ft, pt, "error_after_ts", "more accurate", "less accurate", "rad after ts"
            ),
            ft_peak=_versus(ft, pt, "peak_torque", "lower", "higher", "N·m"),
            pd_error=_versus(pd, pt, "error_after_ts", "more accurate", "less accurate", "rad"),
            pd_peak=_versus(pd, pt, "peak_torque", "lower", "higher", "N·m"),
        ),
        line(
            "keeps_claim",
            "cost_under_noise",
            sigma=f"{worst:g}",
            ft_error=_versus(ft_noise, pt_noise, "error_at_ts", "smaller", "larger", "rad"),
            ft_peak=_versus(ft_noise, pt_noise, "peak_torque", "smaller", "larger", "N·m"),
        ),
    ]


def _tradeoff_section(records) -> str:
    """The trade-off's subsection (``templates/keeps_claim_tradeoff.md``), no final newline."""
    if records is None:
        return line("keeps_claim", "tradeoff_skipped")
    torque = [r for r in records if r["reading"] == "torque"]
    return fill(
        "keeps_claim_tradeoff.md",
        without_noise=tradeoff.markdown(torque, 0.0),
        with_noise=tradeoff.markdown(torque, 1e-3),
        findings="\n".join(answer(records)),
    ).removesuffix("\n")


def render(section) -> str:
    """The section in Markdown (``templates/keeps_claim.md`` filled in)."""
    figures = [
        line(
            "keeps_claim",
            "figures",
            reading=reading,
            links=", ".join(
                line("keeps_claim", "figure_link", name=n.split("/")[-1], path=n) for n in names
            ),
        )
        for reading, names in section["figures"].items()
    ]
    return fill(
        "keeps_claim.md",
        main_table=case_table(section["main"]),
        targets_table=markdown_table([_cells(t) for t in section["targets"]], TARGET_COLUMNS),
        tradeoff=_tradeoff_section(section["tradeoff"]),
        figures="\n".join(figures),
    )


__all__ = ["answer", "render", "run"]
