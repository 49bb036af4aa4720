"""Attitude laws as the inner loop of one position loop, flying a figure of eight in wind.

Every law flies the same 200 flights: the paper's 2 kg vehicle (``[vehicle] preset =
"paper"``, with parasitic drag :data:`DRAG`, through which the wind acts), Lee's SE(3)
position loop (RotorPy's gains) at 1 kHz with the law inside at 1 kHz, the default
Lissajous figure of eight (1 m by 0.5 m, 10 s round) at 5 m for 20 s, under MIL-F-8785C
light low-altitude Dryden turbulence (W₂₀ = 7.7 m/s at 5 m, carried at 2 m/s; every
flight its own field) from starts drawn uniformly within ±0.5 m of the trajectory's
first point and at rest. The laws run at their defaults: nothing is tuned.

Run: ``python examples/flight_study.py --out docs/flight-study`` (about a minute of
compute per law after compilation). Writes ``study.md``, ``study.json`` and
``figures/*.png``; the text's numbers are computed from the flights.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np

#: The laws flown: a label, the kind and its parameters (the defaults, or another ts).
LAWS = {
    "paper-ppt": ("paper-ppt", {}),
    "paper-ppt (ts = 1 s)": ("paper-ppt", {"ts": 1.0}),
    "pt-observer": ("pt-observer", {}),
    "pt-observer (ts = 1 s)": ("pt-observer", {"ts": 1.0}),
    "px4": ("px4", {}),
    "se3-attitude": ("se3-attitude", {}),
    "backstepping": ("backstepping", {}),
}
#: Light turbulence: the wind at 20 ft, m/s (MIL-F-8785C).
LIGHT = 7.7
HEIGHT, AIRSPEED, DURATION, SPREAD = 5.0, 2.0, 20.0, 0.5
#: Parasitic drag, N/(m/s)² per body axis: RotorPy's Hummingbird's (0.5e-2, 0.5e-2, 1e-2)
#: scaled by the square of the arm length (0.25 m against 0.17 m). The wind acts through it.
DRAG = (0.011, 0.011, 0.022)


def document(law: str, start, run: int, seed: int, parameters=None) -> dict:
    """One flight of the study as a scenario document."""
    from prescribed.model.wind import Dryden

    wind = Dryden.low_altitude(HEIGHT, LIGHT, AIRSPEED)
    return {
        "duration": DURATION,
        "plant": {"model": "rigid-body", "drag": True},
        "vehicle": {"preset": "paper", "drag": list(DRAG)},
        "initial": {"position": list(start)},
        "trajectory": {"kind": "lissajous", "height": HEIGHT},
        "position": {"kind": "se3"},
        "controller": {"kind": law, **(parameters or {})},
        "wind": {
            "kind": "dryden",
            "sigma": list(wind.sigma),
            "length_scale": list(wind.length_scale),
            "airspeed": AIRSPEED,
            "seed": seed,
            "run": run,
        },
        "simulation": {"dt": 0.001},
    }


def starts(count: int, seed: int) -> np.ndarray:
    """Start positions (count, 3), m: uniform within ±SPREAD of (0, 0, HEIGHT)."""
    rng = np.random.default_rng(seed)
    return np.array([0.0, 0.0, HEIGHT]) + rng.uniform(-SPREAD, SPREAD, (count, 3))


def fly_law(law: str, parameters: dict, points: np.ndarray, seed: int):
    """The batch of flights of one law, and its scenarios."""
    from prescribed.scenario import parse_scenario
    from prescribed.sim.flight_batch import simulate_flights

    flights = [parse_scenario(document(law, p, i, seed, parameters)) for i, p in enumerate(points)]
    return simulate_flights(flights), flights


def summary(batch) -> dict:
    """Medians, 95th percentiles and counts of one law's flights."""
    ok = np.array([s == "ok" for s in batch.status])
    out = {
        "runs": len(ok),
        "ok": int(ok.sum()),
        "statuses": {s: batch.status.count(s) for s in sorted(set(batch.status))},
    }
    for name in (
        "position_rmse",
        "position_max_error",
        "attitude_rmse",
        "saturation_time",
        "energy",
        "torque_peak_x",
        "torque_peak_y",
        "torque_peak_z",
        "thrust_peak",
    ):
        values = batch.metric(name)[ok]
        out[name] = (
            {"median": float(np.median(values)), "p95": float(np.percentile(values, 95))}
            if ok.any()
            else None
        )
    saturated = batch.metric("saturation_time")[ok] > 0
    out["runs_saturated"] = int(saturated.sum())
    return out


def _fmt(entry, key="median", digits=3) -> str:
    return "—" if entry is None else f"{entry[key]:.{digits}g}"


def first_flight(result) -> dict:
    """What flight 0 shows: torque at 0.5 s, the largest roll or pitch error (wrapped to
    (−π, π]) and when it ended."""
    rec = result.record[~np.isnan(result.record[:, 0])]
    error = np.abs((rec[:, 14:16] - rec[:, 20:22] + np.pi) % (2 * np.pi) - np.pi).max(axis=1)
    early = min(round(0.5 / (rec[1, 0] - rec[0, 0])), len(rec) - 1)
    return {
        "torque_at_0_5": float(np.linalg.norm(rec[early, 24:27])),
        "largest_attitude_error": float(error.max()),
        "at": float(rec[int(np.argmax(error)), 0]),
        "end": float(rec[-1, 0]),
    }


def write_page(out: Path, results: dict, count: int, seed: int) -> None:
    """``study.md`` from the summaries: a table and what it says."""
    rows = []
    for law, s in results.items():
        statuses = ", ".join(f"{k} {v}" for k, v in s["statuses"].items())
        torque = (
            None
            if s["torque_peak_x"] is None
            else {"median": max(s[f"torque_peak_{a}"]["median"] for a in "xy")}
        )
        rows.append(
            f"| `{law}` | {s['ok']}/{s['runs']} ({statuses}) | "
            f"{_fmt(s['position_rmse'])} / {_fmt(s['position_rmse'], 'p95')} | "
            f"{_fmt(s['position_max_error'])} | "
            f"{_fmt(s['attitude_rmse'])} / {_fmt(s['attitude_rmse'], 'p95')} | "
            f"{_fmt(torque)} | {_fmt(s['saturation_time'], 'p95')} "
            f"({s['runs_saturated']} run{'s' if s['runs_saturated'] != 1 else ''}) | "
            f"{_fmt(s['energy'], digits=4)} |"
        )
    flying = {law: s for law, s in results.items() if s["ok"] == s["runs"]}
    best = min(flying, key=lambda law: flying[law]["position_rmse"]["median"]) if flying else None
    lines = [
        "# Attitude laws in the loop: a figure of eight in turbulence",
        "",
        f"{count} flights per law (seed {seed}), generated by `examples/flight_study.py`: the "
        f"paper's 2 kg vehicle with parasitic drag {DRAG} N/(m/s)² (RotorPy's Hummingbird's "
        "scaled by the square of the arm length; the wind acts through it), Lee's SE(3) "
        "position loop with RotorPy's gains at 1 kHz and the attitude law inside at 1 kHz, "
        "the default Lissajous figure of eight (1 m by "
        f"0.5 m, 10 s round) at {HEIGHT:g} m for {DURATION:g} s, MIL-F-8785C light "
        f"low-altitude Dryden turbulence (W₂₀ = {LIGHT} m/s, carried at {AIRSPEED:g} m/s, "
        f"each flight its own field), starts uniform within ±{SPREAD} m of the first point, "
        "at rest. Every law at its defaults, nothing tuned. Medians (and 95th percentiles) "
        "over the flights that ended `ok`.",
        "",
        "| law | ok | position RMSE (m) | max position error (m) | attitude RMSE (rad) | "
        "peak roll/pitch torque (N·m) | saturated time, p95 (s) | energy (J) |",
        "|---|---|---|---|---|---|---|---|",
        *rows,
        "",
        "![position RMSE per law](figures/position_rmse.png)",
        "",
        "![paths from one start](figures/paths.png)",
        "",
        "## What it says",
        "",
    ]
    if best is None:
        lines.append("No law flew every flight to the end.")
    else:
        b = flying[best]
        lines.append(
            f"- **`{best}` flies best** of the laws that flew every flight: median "
            f"position RMSE "
            f"{b['position_rmse']['median']:.3g} m, attitude RMSE "
            f"{b['attitude_rmse']['median']:.3g} rad, at a median peak roll/pitch "
            f"torque of {max(b[f'torque_peak_{a}']['median'] for a in 'xy'):.3g} "
            f"N·m, {b['runs_saturated']} of {b['runs']} flights touching a rotor "
            f"limit, and {b['energy']['median']:.4g} J of rotor energy."
        )
        for law, s in flying.items():
            if law != best:
                lines.append(
                    f"- `{law}`: median position RMSE {s['position_rmse']['median']:.3g} m "
                    f"({s['position_rmse']['median'] / b['position_rmse']['median']:.2f}× "
                    f"`{best}`'s), peak torque "
                    f"{max(s[f'torque_peak_{a}']['median'] for a in 'xy'):.3g} N·m, "
                    f"energy {s['energy']['median']:.4g} J."
                )
    for law, s in results.items():
        if s["ok"] < s["runs"]:
            lost = ", ".join(f"{v} {k}" for k, v in s["statuses"].items() if k != "ok")
            f = s["first_lost"]
            verdict = (
                "does not fly the figure"
                if s["ok"] < s["runs"] / 2
                else f"flies {s['ok']} of the {s['runs']} flights"
            )
            lines.append(
                f"- `{law}` {verdict}: {lost} of {s['runs']} flights. In "
                f"flight {f['flight']}, the first lost, it commands "
                f"{f['torque_at_0_5']:.2g} N·m at t = 0.5 s "
                f"while the position loop asks for a tilt, the roll or pitch error "
                f"reaches {f['largest_attitude_error']:.2f} rad (at t = "
                f"{f['at']:.2f} s) and the flight ends at t = {f['end']:.2f} s."
            )
    lines += [
        "",
        "A prescribed-time law's gain starts small and grows without bound as t "
        "nears ts (eqs. 17 and 21 with ts counted from t = 0): as an inner loop from "
        "t = 0 it lets the attitude error grow while its gain is small. With ts = 1 s "
        "its after-ts law takes over after a second; the rows with ts = 1 s show what "
        "that costs in torque (the peak is commanded near ts; the rotors clip it).",
    ]
    (out / "study.md").write_text("\n".join(lines) + "\n")


def plot(out: Path, batches: dict, examples: dict) -> None:
    """Box plots of position RMSE and paths of the first flight per law."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    figures = out / "figures"
    figures.mkdir(parents=True, exist_ok=True)
    fig, ax = plt.subplots(figsize=(7, 3.6))
    names = list(batches)
    data = [b.metric("position_rmse")[[s == "ok" for s in b.status]] for b in batches.values()]
    ax.boxplot([d if len(d) else [np.nan] for d in data], tick_labels=names)
    ax.tick_params(axis="x", labelrotation=30, labelsize=7)
    ax.set_yscale("log")
    ax.set_ylabel("position RMSE (m)")
    ax.set_title("flights that ended ok")
    fig.tight_layout()
    fig.savefig(figures / "position_rmse.png", dpi=120)
    plt.close(fig)
    fig, ax = plt.subplots(figsize=(7, 4))
    for law, result in examples.items():
        ax.plot(result.position[:, 0], result.position[:, 1], lw=0.9, label=law)
    any_result = next(iter(examples.values()))
    ax.plot(any_result.record[:, 17], any_result.record[:, 18], "k--", lw=0.8, label="reference")
    ax.set_xlim(-2, 2)
    ax.set_ylim(-1.5, 1.5)
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.set_aspect("equal")
    ax.legend(fontsize=7, loc="upper right")
    ax.set_title("flight 0 of each law (x-y)")
    fig.tight_layout()
    fig.savefig(figures / "paths.png", dpi=120)
    plt.close(fig)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=Path("flight-study"))
    parser.add_argument("--runs", type=int, default=200)
    parser.add_argument("--seed", type=int, default=2026)
    parser.add_argument(
        "--laws", default=",".join(LAWS), help="comma-separated labels of LAWS or kinds"
    )
    args = parser.parse_args()
    args.out.mkdir(parents=True, exist_ok=True)
    points = starts(args.runs, args.seed)
    batches, examples, results = {}, {}, {}
    for law in args.laws.split(","):
        kind, parameters = LAWS.get(law, (law, {}))
        batch, flights = fly_law(kind, parameters, points, args.seed)
        batches[law], results[law] = batch, summary(batch)
        examples[law] = flights[0].simulate()
        lost = [i for i, status in enumerate(batch.status) if status != "ok"]
        if lost:
            results[law]["first_lost"] = {
                "flight": lost[0],
                **first_flight(flights[lost[0]].simulate()),
            }
        print(f"{law}: {results[law]['ok']}/{args.runs} ok", flush=True)
    (args.out / "study.json").write_text(
        json.dumps({"runs": args.runs, "seed": args.seed, "laws": results}, indent=2) + "\n"
    )
    write_page(args.out, results, args.runs, args.seed)
    plot(args.out, batches, examples)


if __name__ == "__main__":
    main()
