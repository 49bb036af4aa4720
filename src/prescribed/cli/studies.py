"""``prescribed reproduce`` and ``large-angles``: the seed paper's study and its companion."""

from __future__ import annotations

from pathlib import Path

from .common import EXIT_OK, InputError, claim, law_names, out_error

#: The most initial states per set ``large-angles`` accepts.
MAX_LARGE_ANGLE_RUNS = 100_000


def reproduce(args) -> int:
    from ..reproduction.report import reproduce as write_reproduction

    try:
        with claim(args.out, "reproduce", args.overwrite):
            write_reproduction(
                Path(args.out), adaptive=not args.no_adaptive, tradeoff=not args.no_tradeoff
            )
    except OSError as exc:
        raise out_error(args.out, exc) from None
    print(f"wrote {Path(args.out) / 'summary.md'}")
    return EXIT_OK


def large_angles(args) -> int:
    from ..reproduction.large_angles import default_laws, write_study

    if not 1 <= args.runs <= MAX_LARGE_ANGLE_RUNS:
        raise InputError(
            f"--runs: must be an integer in [1, {MAX_LARGE_ANGLE_RUNS}], got {args.runs}"
        )
    laws = default_laws()
    if args.controllers is not None:
        laws = law_names(args.controllers, "--controllers", None)
    try:
        with claim(args.out, "large-angles", args.overwrite):
            write_study(Path(args.out), runs=args.runs, laws=laws)
    except OSError as exc:
        raise out_error(args.out, exc) from None
    print(f"wrote {Path(args.out) / 'large_angles.md'}")
    return EXIT_OK
