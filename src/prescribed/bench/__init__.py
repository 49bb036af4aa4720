"""Where a law stands: a suite of tracks, scorecards per law, a leaderboard of Pareto fronts.

``prescribed bench --laws paper-ppt,my_laws:PD --out DIR`` runs every track of a suite
(:mod:`.suite`) for every law (:mod:`.run`) and writes ``DIR/leaderboard.md``, ``.html``
and ``.json`` (:mod:`.leaderboard`, :mod:`.figures`). ``prescribed tune KIND`` tunes a
law's declared fields (:mod:`.space`) by CMA-ES (:mod:`.tuning`) on runs the bench never
scores (:mod:`.objective`); ``bench --tuned --budget N`` tunes every law alike first.
"""

from __future__ import annotations

from pathlib import Path

from .leaderboard import SUMMARY_FORMULA, pareto_layers, write_leaderboard
from .run import bench_law, check_card, compare_cards, folder_name, summarise_track
from .suite import Suite, load_suite, suite_from_document
from .tuning import DEFAULT_RUNS, TuneError, check_tuning, tune


def run_bench(suite: Suite, laws, out, progress=True, figures=True, budget=None) -> dict:
    """Run ``suite`` for each of ``laws`` (kinds) into ``out``; write every card and the
    leaderboard; return ``{"cards": [...], "board": ..., "reused": {law: [tracks]}}``.

    With a ``budget``, each law is first tuned with that many evaluations on the tuning
    runs of the suite's tracks (:func:`tune_for_bench`, into ``out/<law>/tuning``), then
    scored with its tuned parameters on the bench's runs. Pairs already finished in
    ``out`` by the same code and suite are not run again.
    """
    out = Path(out)
    cards = []
    for law in laws:
        tuning = (
            None
            if budget is None
            else tune_for_bench(suite, law, out / folder_name(law) / "tuning", budget, progress)
        )
        cards.append(bench_law(suite, law, out, progress=progress, tuning=tuning))
    reused = {card["law"]: card.pop("_reused") for card in cards}
    board = write_leaderboard(cards, out, figures=figures)
    return {"cards": cards, "board": board, "reused": reused}


def tune_for_bench(suite: Suite, law: str, folder, budget: int, progress=True) -> dict:
    """What a tuned bench records of ``law``: ``{"budget", "parameters", "objective",
    "initial_objective", "runs", "folder"}`` after :func:`tune` with the defaults of
    :mod:`.tuning` (parameters None for a law with no tunable field)."""
    from .space import RangeError

    try:
        check_tuning(law, suite, budget)
    except RangeError as exc:  # no tunable field: scored with its defaults, as said
        return {"budget": budget, "parameters": None, "why": str(exc)}
    from ..output.files import remove_stale_temporaries

    if Path(folder).is_dir():  # a killed tuning's half-written files (the bench holds the lock)
        remove_stale_temporaries(Path(folder))
    made = tune(law, suite, folder, budget, progress=progress)
    return {
        "budget": budget,
        "parameters": made["parameters"],
        "objective": made["best"]["objective"],
        "initial_objective": made["rows"][0]["objective"],
        "runs": DEFAULT_RUNS,
        "folder": "tuning",
    }


__all__ = [
    "SUMMARY_FORMULA",
    "Suite",
    "TuneError",
    "bench_law",
    "check_card",
    "compare_cards",
    "folder_name",
    "load_suite",
    "pareto_layers",
    "run_bench",
    "suite_from_document",
    "summarise_track",
    "tune",
    "tune_for_bench",
    "write_leaderboard",
]
