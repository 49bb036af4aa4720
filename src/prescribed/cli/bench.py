"""``prescribed bench`` and ``tune``: where laws stand on a suite, and tuning them."""

from __future__ import annotations

import sys
from pathlib import Path

from .common import EXIT_OK, EXIT_STATUS, InputError, claim, input_cap, law_names, out_error


def _tracks(text, suite):
    """The tracks --tracks names (all when None)."""
    if text is None:
        return None
    names = [n.strip() for n in text.split(",")]
    if not all(names):
        raise InputError(f"--tracks: an empty name in {text!r}")
    known = [t.name for t in suite.tracks]
    for name in names:
        if name not in known:
            raise InputError(f"--tracks: unknown track {name!r}; the suite has {', '.join(known)}")
    return names


def _suite(args, runs=None, seed=None):
    """The suite of --suite with the tracks of --tracks."""
    import dataclasses

    from ..bench import load_suite
    from ..scenario.schema import ScenarioError

    cap = input_cap(args)
    try:
        suite = load_suite(args.suite, cap).with_runs(runs, seed)
    except ScenarioError as exc:
        raise InputError(f"--suite {args.suite}: {exc}") from None
    tracks = _tracks(args.tracks, suite)
    if tracks is not None:
        suite = dataclasses.replace(
            suite, tracks=tuple(t for t in suite.tracks if t.name in tracks)
        )
    return suite


def _check_budget_option(args) -> None:
    if args.budget is not None and args.budget < 1:
        raise InputError(f"--budget: must be a whole number of evaluations ≥ 1, got {args.budget}")


def _needs_cma() -> None:
    from ..bench.tuning import _cma

    try:
        _cma()
    except ImportError as exc:
        raise InputError(str(exc)) from None


def bench(args) -> int:
    from ..bench import run_bench
    from ..blocks.compile import BlockError
    from ..output.files import remove_stale_temporaries
    from ..scenario.schema import ScenarioError
    from ..study.sweep import MAX_RUNS

    if args.check is not None:
        return _check(args)
    if args.laws is None or args.out is None:
        raise InputError("bench: give --laws and --out (or --check CARD)")
    if args.runs is not None and not 1 <= args.runs <= MAX_RUNS:
        raise InputError(f"--runs: must be an integer in [1, {MAX_RUNS}], got {args.runs}")
    if args.seed is not None and not 0 <= args.seed < 2**63:
        raise InputError(f"--seed: must be an integer in [0, 2**63), got {args.seed}")
    _check_budget_option(args)
    if args.tuned != (args.budget is not None):
        raise InputError("--tuned and --budget N go together")
    suite = _suite(args, args.runs, args.seed)
    flights = [t.name for t in suite.tracks if t.flight]
    if args.tuned and flights:
        raise InputError(
            f"--tuned: track {flights[0]} is a flight track, scored but never tuned on; "
            "tune on attitude tracks (--tracks)"
        )
    if args.tuned:  # after the input's own errors, as for tune
        _needs_cma()
    laws = law_names(args.laws, "--laws", None)
    out = Path(args.out)
    with claim(args.out, "bench", args.overwrite):
        for law_folder in (p for p in out.iterdir() if p.is_dir() and not p.is_symlink()):
            remove_stale_temporaries(law_folder)  # a killed bench's half-written pair files
        try:
            made = run_bench(suite, laws, out, budget=args.budget)
        except (BlockError, ScenarioError) as exc:  # a law that raised, or that the suite's
            raise InputError(f"--laws: {exc}") from None  # scenario refuses
        except OSError as exc:
            raise out_error(args.out, exc) from None
    reused = sum(len(v) for v in made["reused"].values())
    runs = len(suite.tracks) * suite.runs
    tuned = f"tuned with a budget of {args.budget} evaluations, " if args.tuned else ""
    print(
        f"{tuned}benched {len(laws)} law(s) on {len(suite.tracks)} track(s) of suite "
        f"{suite.title or args.suite}, {suite.runs} runs each ({runs} per law); "
        f"{reused} finished law/track pair(s) read back; wrote {out / 'leaderboard.md'}, "
        "leaderboard.html, leaderboard.json and a card.json per law"
    )
    return EXIT_OK


def tune(args) -> int:
    from ..bench.objective import DEFAULT_PEAK_TORQUE
    from ..bench.space import RangeError
    from ..bench.tuning import DEFAULT_RUNS, TuneError, check_tuning
    from ..bench.tuning import tune as tune_law
    from ..blocks.compile import BlockError
    from ..control.registry import UnknownLawError
    from ..scenario.schema import ScenarioError

    runs = DEFAULT_RUNS if args.runs is None else args.runs
    limit = DEFAULT_PEAK_TORQUE if args.peak_torque is None else args.peak_torque
    if not 1 <= runs <= 100_000:
        raise InputError(f"--runs: must be an integer in [1, 100000], got {runs}")
    if not 0 <= args.seed < 2**32 - 1:
        raise InputError(f"--seed: must be an integer in [0, 2**32 - 1), got {args.seed}")
    if not (limit > 0 and limit < float("inf")):
        raise InputError(f"--peak-torque: must be a finite number of N·m > 0, got {limit:g}")
    _check_budget_option(args)
    suite = _suite(args)
    cap = input_cap(args)
    try:
        check_tuning(args.kind, suite, args.budget, limit, args.ranges, cap)
    except UnknownLawError as exc:
        raise InputError(f"{args.kind!r}: {exc}") from None
    except TuneError as exc:
        raise InputError(str(exc)) from None
    except (RangeError, ScenarioError) as exc:
        raise InputError(f"--ranges {args.ranges}: {exc}" if args.ranges else str(exc)) from None
    _needs_cma()
    with claim(args.out, "tune", args.overwrite):
        try:
            made = tune_law(
                args.kind,
                suite,
                args.out,
                args.budget,
                runs,
                args.seed,
                limit,
                args.ranges,
                max_bytes=cap,
            )
        except TuneError as exc:
            raise InputError(f"--out {exc}") from None
        except (BlockError, ScenarioError) as exc:  # a law that raised, or refuses the suite
            raise InputError(f"{args.kind}: {exc}") from None
        except OSError as exc:
            raise out_error(args.out, exc) from None
    best, out = made["best"], Path(args.out)
    print(
        f"tuned {args.kind}: {len(made['rows'])} evaluations ({made['reused']} read back), "
        f"objective {made['rows'][0]['objective']:.4g} at the defaults, best "
        f"{best['objective']:.4g} ({'feasible' if best['feasible'] else 'infeasible'}); "
        f"wrote {out / 'best.toml'}, tuning.parquet and convergence.png"
    )
    return EXIT_OK


def _check(args) -> int:
    import tempfile

    from ..bench import check_card
    from ..blocks.compile import BlockError
    from ..scenario.schema import ScenarioError

    try:
        with tempfile.TemporaryDirectory(prefix="prescribed-check-") as work:
            differences, code = check_card(args.check, work)
    except ScenarioError as exc:  # before ValueError, which it is
        raise InputError(f"--check {args.check}: suite: {exc}") from None
    except ValueError as exc:
        raise InputError(f"--check: {exc}") from None
    except (BlockError, LookupError) as exc:  # a law that raised, or is no longer found
        raise InputError(f"--check {args.check}: law: {exc}") from None
    for line in code:  # the figures decide; a change of code is said
        print(f"note: the code changed since the card: {line}")
    if not differences:
        print(f"{args.check}: every figure agrees with a rerun")
        return EXIT_OK
    for line in differences:
        print(f"differs: {line}")
    print(
        f"prescribed: bench --check: {len(differences)} figure(s) of {args.check} differ from "
        f"a rerun, first {differences[0]}",
        file=sys.stderr,
    )
    return EXIT_STATUS
