"""The leaderboard of a bench: Pareto fronts per track, every figure, one summary rank.

There is no single score. On each track a law is placed on the plane (accuracy,
effort) = (p95 of max|z1| at the deadline, a run not ending ``ok`` counted as
infinite; p95 of the peak torque, N·m), both to be minimised. Its Pareto layer is
1 when no other law is at least as good on both and better on one, 2 when only
layer-1 laws beat it, and so on, first among the laws that keep the track's claim
(p95 accuracy within its tolerance: at least 95 % of their runs succeed), then among
the others, whose layers all come after. The
summary rank orders the laws by their mean
layer over the tracks (:data:`SUMMARY_FORMULA`), printed beside the rank.

A flight track (:mod:`.flight_track`) has its own plane, (p95 of the position RMSE, m,
a run not ending ``ok`` counted as infinite; p95 of the peak torque, N·m), and its own
columns (:data:`FLIGHT_COLUMNS`); its layers count in the summary rank as any track's.
"""

from __future__ import annotations

import html
import json
import math
from pathlib import Path

from ..output.files import atomic_write_text
from .findings import board_findings
from .flight_track import FLIGHT_PARETO

SUMMARY_FORMULA = (
    "mean Pareto layer over the tracks (1 = on the track's front of p95 error "
    "at the deadline vs p95 peak torque, first among the laws whose p95 is within the "
    "tolerance, then the others); lower is better, equal means share a rank"
)
#: The formula of a suite of flight tracks only, and of a suite of both kinds.
FLIGHT_SUMMARY_FORMULA = (
    "mean Pareto layer over the tracks (1 = on the track's front of p95 position RMSE "
    "vs p95 peak torque, first among the laws whose p95 is within the tolerance, then the "
    "others); lower is better, equal means share a rank"
)
MIXED_SUMMARY_FORMULA = (
    "mean Pareto layer over the tracks (1 = on the track's front of p95 error at the "
    "deadline, on a flight track p95 position RMSE, vs p95 peak torque, first among the "
    "laws whose p95 is within the tolerance, then the others); lower is better, equal "
    "means share a rank"
)


def is_flight_track(entry: dict) -> bool:
    """Whether a board's track entry (or a track summary) is a flight track's."""
    return entry.get("kind") == "flight"


def formula(board: dict) -> str:
    """The summary rank's formula for the kinds of track on ``board``."""
    flights = [is_flight_track(t) for t in board["tracks"].values()]
    if flights and all(flights):
        return FLIGHT_SUMMARY_FORMULA
    return MIXED_SUMMARY_FORMULA if any(flights) else SUMMARY_FORMULA


def _key(value) -> float:
    return math.inf if value is None or (isinstance(value, float) and math.isnan(value)) else value


def dominates(a, b) -> bool:
    """Whether point ``a`` = (x, y) dominates ``b`` (≤ on both, < on one; None is ∞)."""
    ax, ay, bx, by = _key(a[0]), _key(a[1]), _key(b[0]), _key(b[1])
    return ax <= bx and ay <= by and (ax < bx or ay < by)


def pareto_layers(points: dict, tol: float | None = None) -> dict:
    """{name: layer} for ``points`` = {name: (x, y)}, both minimised; layer 1 is the front.

    Peeling: the front of what is left is the next layer. Equal points share a layer.
    The laws that keep the track's claim (accuracy x ≤ ``tol``: at least 95 % of their
    runs succeed) are layered first, the others after all of them, each group peeled
    among itself: a law that does not keep the claim is never placed beside one that
    does because it spends less torque. Without ``tol`` the first group is every point
    whose x is finite.
    """
    bound = math.inf if tol is None else tol
    keep = {n: p for n, p in points.items() if _key(p[0]) < math.inf and _key(p[0]) <= bound}
    rest = {n: p for n, p in points.items() if n not in keep}
    layers = _peel(keep, 1)
    return {**layers, **_peel(rest, 1 + max(layers.values(), default=0))}


def _peel(points: dict, first: int) -> dict:
    """:func:`pareto_layers` of one tier, its layers numbered from ``first``."""
    left, layers, layer = dict(points), {}, first
    while left:
        front = [n for n, p in left.items() if not any(dominates(q, p) for q in left.values())]
        for name in front:
            layers[name] = layer
            del left[name]
        layer += 1
    return layers


def claim_tol(summaries: dict) -> float | None:
    """The tolerance of a track's claim from its laws' summaries (rad, or m on a flight
    track), None when they give none."""
    for summary in summaries.values():
        tol = summary.get("position_tol", summary.get("tol"))
        if tol is not None:
            return float(tol)
    return None


def summary_ranks(layers_by_track: dict) -> dict:
    """{law: {"mean_layer", "rank"}} from {track: {law: layer}} (see :data:`SUMMARY_FORMULA`)."""
    laws = sorted({law for layers in layers_by_track.values() for law in layers})
    means = {
        law: sum(t[law] for t in layers_by_track.values() if law in t)
        / max(1, sum(law in t for t in layers_by_track.values()))
        for law in laws
    }
    order = sorted(set(means.values()))
    return {
        law: {
            "mean_layer": means[law],
            "rank": 1 + sum(1 for other in means.values() if other < means[law]),
        }
        for law in laws
        if order
    }


def setting(card: dict) -> str:
    """How a card's law was set: ``"tuned, budget N"`` or ``"defaults"``."""
    tuning = card.get("tuning") or {}
    return f"tuned, budget {tuning['budget']}" if tuning.get("parameters") else "defaults"


def build(cards: list[dict]) -> dict:
    """The leaderboard record of ``cards`` (one per law, all of the same suite)."""
    tracks: dict[str, dict] = {}
    for card in cards:
        for name, summary in card["tracks"].items():
            tracks.setdefault(name, {})[card["law"]] = summary
    layers = {
        name: pareto_layers(
            {law: (s["accuracy"], s["effort"]) for law, s in laws.items()}, claim_tol(laws)
        )
        for name, laws in tracks.items()
    }
    flights = {name for name, laws in tracks.items() if any(map(is_flight_track, laws.values()))}
    first = cards[0]["suite"] if cards else {}
    keys = ("title", "version", "deadline", "tol", "runs", "seed")
    board = {
        "suite": {k: first.get(k) for k in (*keys, *(["position_tol"] if flights else []))},
        "package": cards[0]["package"] if cards else None,
        "laws": [card["law"] for card in cards],
        "settings": {card["law"]: setting(card) for card in cards},
        "pareto": {
            "x": "accuracy: p95 of max|z1| at the deadline (rad), a run not ok = inf",
            "y": "effort: p95 of peak |tau| over the ok runs (N·m)",
        },
        **({"pareto_flight": dict(FLIGHT_PARETO)} if flights else {}),
        "tracks": {
            name: {
                **({"kind": "flight"} if name in flights else {}),
                "laws": laws,
                "pareto_layer": layers[name],
            }
            for name, laws in tracks.items()
        },
    }
    board["summary_rank"] = {"formula": formula(board), "laws": summary_ranks(layers)}
    return board


def _g(value, spec=".3g") -> str:
    if value is None:
        return "—"
    if isinstance(value, float) and math.isinf(value):
        return "∞"
    return format(value, spec) if isinstance(value, float) else str(value)


def _triple(stats: dict) -> str:
    return " / ".join(_g(stats.get(k)) for k in ("p50", "p95", "max"))


#: (heading, function of a summary → text) of every leaderboard column after the law's.
COLUMNS = [
    ("front", None),
    ("success", lambda s: f"{s['success']} / {s['valid']}"),
    ("rate", lambda s: _g(s["success_rate"])),
    ("CP 95 % lower bound", lambda s: _g(s["success_lower_bound_95"])),
    ("max|z1| at deadline p50 / p95 / max (rad)", lambda s: _triple(s["error_at_deadline"])),
    ("max|z1| after deadline p50 / p95 / max (rad)", lambda s: _triple(s["error_after_deadline"])),
    ("settling p50 / p95 / max (s)", lambda s: _triple(s["settling_time"])),
    ("never settled", lambda s: str(s["never_settled"])),
    (
        "peak |τ| p95 / max (N·m)",
        lambda s: f"{_g(s['peak_torque']['p95'])} / {_g(s['peak_torque']['max'])}",
    ),
    ("∫‖τ‖² dt p50 / p95 / max", lambda s: _triple(s["torque_energy"])),
    ("∫|τ̇| dt p50 / p95 / max (N·m)", lambda s: _triple(s["torque_variation"])),
    ("saturated p50 / p95 / max (s)", lambda s: _triple(s["saturation_time"])),
    ("statuses (others 0)", lambda s: ", ".join(f"{k} {v}" for k, v in s["statuses"].items() if v)),
]
#: The columns of a flight track (:mod:`.flight_track`), as :data:`COLUMNS`.
FLIGHT_COLUMNS = [
    *COLUMNS[:4],
    ("position RMSE p50 / p95 / max (m)", lambda s: _triple(s["position_rmse"])),
    ("max position error p50 / p95 / max (m)", lambda s: _triple(s["position_max_error"])),
    ("attitude RMSE p50 / p95 / max (rad)", lambda s: _triple(s["attitude_rmse"])),
    COLUMNS[8],
    (
        "peak thrust p95 / max (N)",
        lambda s: f"{_g(s['thrust_peak']['p95'])} / {_g(s['thrust_peak']['max'])}",
    ),
    ("saturated p50 / p95 / max (s)", lambda s: _triple(s["saturation_time"])),
    ("runs saturated", lambda s: f"{s['saturated_runs']} / {s['statuses'].get('ok', 0)}"),
    ("rotor energy p50 / p95 / max (J)", lambda s: _triple(s["energy"])),
    COLUMNS[-1],
]


def columns(entry: dict) -> list:
    """The columns of a board's track entry: :data:`FLIGHT_COLUMNS` or :data:`COLUMNS`."""
    return FLIGHT_COLUMNS if is_flight_track(entry) else COLUMNS


def _rows(board: dict, track: str) -> list[list[str]]:
    entry = board["tracks"][track]
    laws = sorted(entry["laws"], key=lambda law: (entry["pareto_layer"][law], law))
    rows = []
    for law in laws:
        s = entry["laws"][law]
        cells = (fn(s) for _, fn in columns(entry)[1:])
        rows.append([law, str(entry["pareto_layer"][law]), *cells])
    return rows


def _heads(board: dict, track: str) -> list[str]:
    return ["law", *(h for h, _ in columns(board["tracks"][track]))]


def criteria(board: dict) -> tuple[str, str]:
    """(how a run succeeds, what each track's front sets against what): one sentence each,
    for the kinds of track on ``board``."""
    suite = board["suite"]
    flights = [is_flight_track(t) for t in board["tracks"].values()]
    attitude = (
        f"status ok and max|z1| ≤ {suite['tol']:g} rad at the deadline {suite['deadline']:g} s"
    )
    front = f"{board['pareto']['x']} against {board['pareto']['y']}"
    if not any(flights):
        return f"success = {attitude}", front
    flight = (
        "status ok (not crashed, flyaway, diverged or law_error) and position RMSE ≤ the "
        "track's position_tol (m, under its heading), the law flying as the inner loop of "
        f"the track's position loop (a law with ts given ts = {suite['deadline']:g} s)"
    )
    flight_front = f"{board['pareto_flight']['x']} against {board['pareto_flight']['y']}"
    if all(flights):
        return f"success = {flight}", flight_front
    return (
        f"success = {attitude}; on a flight track, {flight}",
        f"{front}; on a flight track {flight_front}",
    )


def track_note(board: dict, track: str) -> str | None:
    """A flight track's tolerance, in a sentence (None for an attitude track)."""
    entry = board["tracks"][track]
    if not is_flight_track(entry):
        return None
    tol = next(iter(entry["laws"].values()))["position_tol"]
    return f"Flight track: success = status ok and position RMSE ≤ {tol:g} m."


def _md_cell(text: str) -> str:
    return text.replace("|", "\\|")


def markdown(board: dict, figures: dict | None = None) -> str:
    """The leaderboard as Markdown (``figures``: {name: relative path} of PNG files)."""
    suite = board["suite"]
    success, front = criteria(board)
    lines = [
        f"# Leaderboard: suite {suite['title']} (version {suite['version']})",
        "",
        f"{suite['runs']} runs per track, seed {suite['seed']}; {success}; "
        f"prescribed {board['package']}.",
        "",
        f"Each track's front: {front}, both minimised; layer 1 is the Pareto front.",
        "",
        "## Summary rank",
        "",
        f"Formula: {board['summary_rank']['formula']}.",
        "",
        "| rank | law | mean layer | parameters |",
        "|---|---|---|---|",
    ]
    ranks = board["summary_rank"]["laws"]
    settings = board.get("settings", {})
    for law in sorted(ranks, key=lambda k: (ranks[k]["rank"], k)):
        lines.append(
            f"| {ranks[law]['rank']} | {_md_cell(law)} | "
            f"{ranks[law]['mean_layer']:.3g} | {settings.get(law, 'defaults')} |"
        )
    lines += ["", "## Findings", "", *board_findings(board)]
    for track in board["tracks"]:
        heads = _heads(board, track)
        lines += ["", f"## {track}", ""]
        note = track_note(board, track)
        if note:
            lines += [note, ""]
        if figures and track in figures:
            lines += [f"![Pareto plot of {track}]({figures[track]})", ""]
        lines += ["| " + " | ".join(_md_cell(h) for h in heads) + " |", "|" + "---|" * len(heads)]
        lines += ["| " + " | ".join(_md_cell(c) for c in row) + " |" for row in _rows(board, track)]
    return "\n".join(lines) + "\n"


_SORT_JS = """
document.querySelectorAll("table.sortable th").forEach(th => th.addEventListener("click",
  () => { const body = th.closest("table").tBodies[0], rows = [...body.rows], col = th.cellIndex;
  const up = th.dataset.up !== "1"; th.dataset.up = up ? "1" : "0";
  const key = r => { const t = r.cells[col].textContent.trim(), v = parseFloat(t.replace("∞",
    "Infinity")); return isNaN(v) ? t : v; };
  rows.sort((a, b) => { const x = key(a), y = key(b); const c = typeof x === typeof y ?
    (x < y ? -1 : x > y ? 1 : 0) : (typeof x === "number" ? -1 : 1); return up ? c : -c; });
  rows.forEach(r => body.appendChild(r)); }));
"""


def _html_table(heads, rows) -> str:
    head = "".join(f"<th>{html.escape(h)}</th>" for h in heads)
    body = "".join(
        "<tr>" + "".join(f"<td>{html.escape(c)}</td>" for c in row) + "</tr>" for row in rows
    )
    return f'<table class="sortable"><thead><tr>{head}</tr></thead><tbody>{body}</tbody></table>'


def html_page(board: dict, images: dict | None = None) -> str:
    """One self-contained page: sortable tables (click a heading), figures inline
    (``images``: {track or law: base64 PNG})."""
    images = images or {}
    suite = board["suite"]
    ranks = board["summary_rank"]["laws"]
    success, front = criteria(board)
    parts = [
        f"<h1>Leaderboard: suite {html.escape(str(suite['title']))} "
        f"(version {suite['version']})</h1>",
        f"<p>{suite['runs']} runs per track, seed {suite['seed']}; {html.escape(success)}; "
        f"prescribed {html.escape(str(board['package']))}. Click a heading to sort.</p>",
        f"<p>Fronts: {html.escape(front)}, both minimised.</p>",
        "<h2>Summary rank</h2>",
        f"<p>Formula: {html.escape(board['summary_rank']['formula'])}.</p>",
        _html_table(
            ["rank", "law", "mean layer", "parameters"],
            [
                [
                    str(ranks[law]["rank"]),
                    law,
                    f"{ranks[law]['mean_layer']:.3g}",
                    board.get("settings", {}).get(law, "defaults"),
                ]
                for law in sorted(ranks, key=lambda k: (ranks[k]["rank"], k))
            ],
        ),
    ]
    for track in board["tracks"]:
        parts.append(f"<h2>{html.escape(track)}</h2>")
        note = track_note(board, track)
        if note:
            parts.append(f"<p>{html.escape(note)}</p>")
        if track in images:
            parts.append(
                f'<img alt="Pareto plot of {html.escape(track)}" '
                f'src="data:image/png;base64,{images[track]}">'
            )
        parts.append(_html_table(_heads(board, track), _rows(board, track)))
    for law in board["laws"]:
        key = f"law:{law}"
        if key in images:
            parts.append(f"<h2>{html.escape(law)}, track by track</h2>")
            parts.append(
                f'<img alt="{html.escape(law)} by track" src="data:image/png;base64,{images[key]}">'
            )
    style = (
        "body{font-family:sans-serif;margin:2em}table{border-collapse:collapse;"
        "margin:1em 0}td,th{border:1px solid #ccc;padding:2px 6px;font-size:90%}"
        "th{cursor:pointer;background:#eee}img{max-width:100%}"
    )
    return (
        '<!DOCTYPE html>\n<html><head><meta charset="utf-8"><title>prescribed '
        f"leaderboard</title><style>{style}</style></head><body>{''.join(parts)}"
        f"<script>{_SORT_JS}</script></body></html>\n"
    )


def write_leaderboard(cards: list[dict], out, figures=True) -> dict:
    """Write ``leaderboard.json``, ``.md`` and ``.html`` (and the figures) into ``out``."""
    out = Path(out)
    board = build(cards)
    atomic_write_text(out / "leaderboard.json", json.dumps(board, indent=2) + "\n")
    relative, images = {}, {}
    if figures:
        from .figures import write_figures

        relative, images = write_figures(board, out)
    atomic_write_text(out / "leaderboard.md", markdown(board, relative))
    atomic_write_text(out / "leaderboard.html", html_page(board, images))
    return board
