"""Figures of a leaderboard: a Pareto plot per track, a strip of track results per law.

A flight track's plot sets the p95 position RMSE (m) against the p95 peak torque, and a
law's strip gives its flight tracks' p95 position RMSE in a panel of their own.
"""

from __future__ import annotations

import base64
import io
import math
from pathlib import Path

from ..output.files import atomic_write_bytes
from .run import folder_name


def _png(fig) -> bytes:
    import matplotlib.pyplot as plt

    buffer = io.BytesIO()
    fig.savefig(buffer, format="png", dpi=110)
    plt.close(fig)
    return buffer.getvalue()


def pareto_figure(board: dict, track: str):
    """Accuracy (p95 max|z1| at the deadline, or a flight track's p95 position RMSE)
    against effort (p95 peak torque) of every law on ``track``, the front joined; a law
    whose accuracy is infinite sits on the right edge."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    entry = board["tracks"][track]
    points = {law: (s["accuracy"], s["effort"]) for law, s in entry["laws"].items()}
    finite_x = [x for x, _ in points.values() if x is not None and x > 0]
    edge = 10 * max(finite_x) if finite_x else 1.0
    fig, ax = plt.subplots(figsize=(6, 4), layout="constrained")
    front = []
    for law, (x, y) in points.items():
        shown_x = edge if x is None else max(x, 1e-16)
        shown_y = math.nan if y is None else max(y, 1e-16)
        if math.isnan(shown_y):
            continue
        layer = entry["pareto_layer"][law]
        ax.scatter(
            [shown_x],
            [shown_y],
            marker="o" if x is not None else ">",
            color="C3" if layer == 1 else "C0",
        )
        ax.annotate(
            f"{law} ({layer})",
            (shown_x, shown_y),
            fontsize=7,
            xytext=(4, 3),
            textcoords="offset points",
        )
        if layer == 1:
            front.append((shown_x, shown_y))
    if len(front) > 1:
        front.sort()
        ax.step(*zip(*front, strict=True), where="post", color="C3", lw=0.8)
    ax.set_xscale("log")
    if any(y is not None and y > 0 for _, y in points.values()):
        ax.set_yscale("log")
    accuracy = (
        "p95 position RMSE (m)"
        if entry.get("kind") == "flight"
        else "p95 max|z1| at the deadline (rad)"
    )
    ax.set_xlabel(f"{accuracy}; ▶ = more than 5 % of runs not ok")
    ax.set_ylabel("p95 peak |τ| (N·m)")
    ax.set_title(f"{track}: Pareto layers in brackets, front in red", fontsize=9)
    return fig


def strip_figure(board: dict, law: str):
    """``law``'s success rate (with its Clopper-Pearson 95 % lower bound) on every track,
    its p95 error at the deadline on the attitude tracks and its p95 position RMSE on the
    flight tracks (a panel for each kind present)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    tracks = [t for t in board["tracks"] if law in board["tracks"][t]["laws"]]
    summaries = [board["tracks"][t]["laws"][law] for t in tracks]
    flight = [s.get("kind") == "flight" for s in summaries]
    panels = int(not all(flight)) + int(any(flight))
    fig, axes = plt.subplots(
        1,
        1 + panels,
        figsize=(4.5 * (1 + panels), 0.35 * len(tracks) + 1.2),
        layout="constrained",
        sharey=True,
    )
    left = axes[0]
    rows = range(len(tracks))
    rate = [s["success_rate"] or 0.0 for s in summaries]
    lower = [s["success_lower_bound_95"] or 0.0 for s in summaries]
    left.barh(rows, rate, color="C0")
    left.scatter(lower, rows, marker="|", color="k", s=120, label="CP 95 % lower bound")
    left.set_xlim(0, 1)
    left.set_yticks(list(rows), tracks, fontsize=8)
    left.invert_yaxis()
    left.set_xlabel("success rate")
    left.legend(fontsize=7, loc="lower right")
    if not all(flight):
        right = axes[1]
        p95 = [
            None if f else s["error_at_deadline"]["p95"]
            for s, f in zip(summaries, flight, strict=True)
        ]
        right.scatter([math.nan if v is None else max(v, 1e-16) for v in p95], rows, color="C1")
        right.axvline(board["suite"]["tol"], color="k", lw=0.8, ls="--")
        right.set_xscale("log")
        right.set_xlim(left=1e-16 if any(v is not None and v <= 1e-16 for v in p95) else None)
        right.set_xlabel("p95 max|z1| at deadline, ok runs (rad); --: tol")
    if any(flight):
        _position_panel(axes[-1], summaries, flight)
    fig.suptitle(law, fontsize=10)
    return fig


def _position_panel(ax, summaries, flight) -> None:
    """The p95 position RMSE of the ``ok`` runs of each flight track (m), its tolerance |."""
    rows = [k for k, f in enumerate(flight) if f]
    p95 = [summaries[k]["position_rmse"]["p95"] for k in rows]
    ax.scatter([math.nan if v is None else max(v, 1e-16) for v in p95], rows, color="C2")
    tols = [summaries[k]["position_tol"] for k in rows]
    ax.scatter(tols, rows, marker="|", color="k", s=120)
    ax.set_xscale("log")
    ax.set_xlabel("p95 position RMSE, ok runs (m); |: position_tol")


def write_figures(board: dict, out) -> tuple[dict, dict]:
    """Write ``figures/pareto-<track>.png`` and ``<law>/strip.png``; return ({track: relative
    path}, {track or "law:<law>": base64 PNG})."""
    out = Path(out)
    relative, images = {}, {}
    for track in board["tracks"]:
        data = _png(pareto_figure(board, track))
        name = f"figures/pareto-{folder_name(track)}.png"
        (out / "figures").mkdir(parents=True, exist_ok=True)
        atomic_write_bytes(out / name, data)
        relative[track] = name
        images[track] = base64.b64encode(data).decode("ascii")
    for law in board["laws"]:
        data = _png(strip_figure(board, law))
        (out / folder_name(law)).mkdir(parents=True, exist_ok=True)
        atomic_write_bytes(out / folder_name(law) / "strip.png", data)
        images[f"law:{law}"] = base64.b64encode(data).decode("ascii")
    return relative, images
