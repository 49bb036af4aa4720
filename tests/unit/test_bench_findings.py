"""The findings of a leaderboard say what its numbers say."""

import math

from prescribed.bench.findings import board_findings, findings_page, tuned_findings


def _entry(success, runs=10, statuses=None, at=1e-6, after=1e-6, effort=1.0):
    statuses = statuses or {"ok": runs}
    return {
        "runs": runs,
        "success": success,
        "statuses": statuses,
        "error_at_deadline": {"p95": at},
        "error_after_deadline": {"p95": after},
        "accuracy": at if statuses.get("ok") == runs else math.inf,
        "effort": effort,
    }


def _board(a, b, layer_a=1, layer_b=2, rank_a=1, rank_b=2):
    return {
        "suite": {"title": "s", "version": 1, "runs": 10, "tol": 0.01, "deadline": 6.0},
        "tracks": {"t": {"laws": {"A": a, "B": b}, "pareto_layer": {"A": layer_a, "B": layer_b}}},
        "summary_rank": {
            "laws": {
                "A": {"rank": rank_a, "mean_layer": layer_a},
                "B": {"rank": rank_b, "mean_layer": layer_b},
            }
        },
        "settings": {"A": "defaults", "B": "tuned, budget 5"},
    }


def test_a_failing_law_is_named_with_how_it_fails():
    board = _board(_entry(10), _entry(2, statuses={"ok": 6, "gimbal_lock": 4}, at=0.3))
    lines = board_findings(board)
    assert lines[0].startswith("- **Summary rank**: `A` (1), `B` (2) lead; `B` is last")
    assert lines[1] == "- **Succeed in every run of every track**: `A`."
    track = lines[2]
    assert "front `A`" in track and "most accurate `A`" in track
    assert "`B` 2/10 (4 gimbal_lock, p95 error at the deadline 0.3 rad)" in track


def test_a_law_within_tol_at_the_deadline_but_not_after_is_named():
    board = _board(_entry(10, at=1e-3, after=0.5), _entry(10, at=1e-4, after=1e-4))
    track = board_findings(board)[2]
    assert "not after it (p95 of max|z1| after): `A` 0.5 rad" in track
    assert "`B` 0.0001" not in track
    assert "no law" not in board_findings(board)[1]


def test_tuning_findings_give_the_rank_the_successes_and_the_torque_ratio():
    defaults = _board(_entry(10, effort=2.0), _entry(3, effort=4.0))
    tuned = _board(_entry(9, effort=1.0), _entry(10, effort=1.0), rank_a=2, rank_b=1)
    lines = tuned_findings(defaults, tuned)
    assert lines[0].startswith("- `B` (tuned): rank 2 → 1; p95 peak torque × 0.25")
    assert "more successes on `t` 3/10 → 10/10" in lines[0]
    assert lines[1].startswith("- `A` (at its defaults: nothing to tune): rank 1 → 2")
    assert "fewer on `t` 10/10 → 9/10" in lines[1]
    page = findings_page(defaults, tuned)
    assert page.count("## ") == 3 and "What tuning changed" in page
