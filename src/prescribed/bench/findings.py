"""What a leaderboard says, in sentences computed from its numbers.

:func:`board_findings` reads one board (``leaderboard.json``, :func:`.leaderboard.build`):
which laws succeed on every track, each track's front and the laws that fail there
(with how: the statuses other than ``ok``, or the p95 error at the deadline against
the tolerance). :func:`tuned_findings` sets a board of tuned laws beside the board of
the same laws at their defaults: the rank each law moves, the tracks where its
success rises or falls, and its p95 peak torque. On a flight track the accuracy is the
p95 position RMSE (m) and a failure is a status other than ``ok`` or a position RMSE
above the track's tolerance. Nothing here is written by hand, so the text stays true
when a number moves.
"""

from __future__ import annotations

import math


def _value(x) -> float:
    """A board's figure, None (a run not ok: no finite value) read as +inf."""
    return math.inf if x is None else float(x)


def _share(entry: dict) -> str:
    return f"{entry['success']}/{entry['runs']}"


def _how_it_fails(entry: dict, tol: float) -> str:
    """The reason runs of one law on one track are not successes, from its figures."""
    lost = {k: v for k, v in entry["statuses"].items() if k != "ok" and v}
    parts = [f"{v} {k}" for k, v in sorted(lost.items(), key=lambda kv: -kv[1])]
    flight = entry.get("kind") == "flight"
    if flight:
        p95, tol, what = entry["position_rmse"]["p95"], entry["position_tol"], "position RMSE"
        unit, above = "m", "position_tol"
    else:
        p95, what, unit, above = (
            entry["error_at_deadline"]["p95"],
            "error at the deadline",
            "rad",
            "tol at the deadline",
        )
    ok = entry["statuses"].get("ok", 0)
    if ok > entry["success"] and p95 is not None and math.isfinite(p95) and p95 > tol:
        parts.append(f"p95 {what} {p95:.2g} {unit}")
    elif ok > entry["success"]:
        parts.append(f"{ok - entry['success']} ok runs above {above}")
    return ", ".join(parts)


def _most_accurate(entry: dict, flight: bool) -> str:
    """What the most accurate law's figures are, as a clause."""
    if flight:
        return (
            f"p95 position RMSE {entry['accuracy']:.2g} m, p95 peak torque "
            f"{_value(entry['effort']):.3g} N·m"
        )
    return (
        f"p95 {entry['accuracy']:.2g} rad at the deadline, p95 peak torque "
        f"{_value(entry['effort']):.3g} N·m"
    )


def board_findings(board: dict) -> list[str]:
    """Findings of one leaderboard, as Markdown lines."""
    tol = board["suite"]["tol"]
    tracks = board["tracks"]
    laws = list(board["summary_rank"]["laws"])
    ranks = board["summary_rank"]["laws"]
    order = sorted(laws, key=lambda k: (ranks[k]["rank"], k))
    leaders = ", ".join(f"`{k}` ({ranks[k]['rank']})" for k in order[:3])
    lines = [
        f"- **Summary rank**: {leaders} lead; `{order[-1]}` is last ({ranks[order[-1]]['rank']})."
    ]
    everywhere = [
        k
        for k in order
        if all(t["laws"][k]["success"] == t["laws"][k]["runs"] for t in tracks.values())
    ]
    lines.append(
        "- **Succeed in every run of every track**: "
        + (", ".join(f"`{k}`" for k in everywhere) if everywhere else "no law")
        + "."
    )
    for name, track in tracks.items():
        layers = track["pareto_layer"]
        front = sorted((k for k in layers if layers[k] == 1), key=lambda k: order.index(k))
        failing = sorted(
            (
                k
                for k in track["laws"]
                if track["laws"][k]["success"] < track["laws"][k]["runs"] / 2
            ),
            key=lambda k: order.index(k),
        )
        flight = track.get("kind") == "flight"
        text = f"- `{name}`: front {', '.join(f'`{k}`' for k in front)}"
        best = min(track["laws"], key=lambda k: (_value(track["laws"][k]["accuracy"]), k))
        entry = track["laws"][best]
        if math.isfinite(_value(entry["accuracy"])):
            text += f"; most accurate `{best}` ({_most_accurate(entry, flight)})"
        if failing:
            text += "; below half the runs: " + "; ".join(
                f"`{k}` {_share(track['laws'][k])} ({_how_it_fails(track['laws'][k], tol)})"
                for k in failing
            )
        late = [
            k
            for k in order
            if not flight
            and _value(track["laws"][k]["error_at_deadline"]["p95"])
            <= tol
            < _value(track["laws"][k]["error_after_deadline"]["p95"])
        ]
        if late:
            text += "; within tol at the deadline but not after it (p95 of max|z1| after): " + (
                ", ".join(
                    f"`{k}` {track['laws'][k]['error_after_deadline']['p95']:.2g} rad" for k in late
                )
            )
        lines.append(text + ".")
    return lines


def tuned_findings(defaults: dict, tuned: dict) -> list[str]:
    """How tuning moved each law: rank, success per track, p95 peak torque (Markdown)."""
    lines = []
    before, after = defaults["summary_rank"]["laws"], tuned["summary_rank"]["laws"]
    settings = tuned.get("settings", {})
    for law in sorted(after, key=lambda k: (after[k]["rank"], k)):
        if law not in before:
            continue
        up, down = [], []
        for name, track in tuned["tracks"].items():
            if name not in defaults["tracks"] or law not in defaults["tracks"][name]["laws"]:
                continue
            old, new = defaults["tracks"][name]["laws"][law], track["laws"][law]
            if new["success"] > old["success"]:
                up.append(f"`{name}` {_share(old)} → {_share(new)}")
            elif new["success"] < old["success"]:
                down.append(f"`{name}` {_share(old)} → {_share(new)}")
        torque = [
            (_value(defaults["tracks"][n]["laws"][law]["effort"]), _value(t["laws"][law]["effort"]))
            for n, t in tuned["tracks"].items()
            if n in defaults["tracks"]
        ]
        finite = [(a, b) for a, b in torque if math.isfinite(a) and math.isfinite(b) and a > 0]
        ratio = (
            f"; p95 peak torque × {_median([b / a for a, b in finite]):.2g} (median over tracks)"
            if finite
            else ""
        )
        how = (
            "at its defaults: nothing to tune"
            if settings.get(law, "defaults") == "defaults"
            else "tuned"
        )
        text = f"- `{law}` ({how}): rank {before[law]['rank']} → {after[law]['rank']}{ratio}"
        if up:
            text += "; more successes on " + ", ".join(up)
        if down:
            text += "; fewer on " + ", ".join(down)
        lines.append(text + ".")
    return lines


def _median(values: list[float]) -> float:
    values = sorted(values)
    mid = len(values) // 2
    return values[mid] if len(values) % 2 else 0.5 * (values[mid - 1] + values[mid])


def findings_page(defaults: dict, tuned: dict | None = None) -> str:
    """A Markdown page: the findings of the defaults' board, and of tuning if given."""
    suite = defaults["suite"]
    lines = [
        f"# What the standard suite says (suite {suite['title']}, version {suite['version']})",
        "",
        f"Computed from the leaderboards' numbers: {suite['runs']} runs per track, success "
        f"= status ok and max|z1| ≤ {suite['tol']:g} rad at the deadline "
        f"{suite['deadline']:g} s.",
        "",
        "## Every law at its defaults",
        "",
        *board_findings(defaults),
    ]
    if tuned is not None:
        lines += [
            "",
            "## Every law tuned alike",
            "",
            *board_findings(tuned),
            "",
            "## What tuning changed",
            "",
            *tuned_findings(defaults, tuned),
        ]
    return "\n".join(lines) + "\n"


__all__ = ["board_findings", "findings_page", "tuned_findings"]
