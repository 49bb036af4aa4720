"""What every command shares: exit codes, the input error, options and their checks.

A command raises :class:`InputError` for bad input; :func:`prescribed.cli.main`
prints it as one line, ``prescribed: error: <message>``, and exits 2.
"""

from __future__ import annotations

import math
import sys

EXIT_OK, EXIT_STATUS, EXIT_INPUT, EXIT_TIMEOUT, EXIT_INTERRUPTED = 0, 1, 2, 3, 130


class InputError(Exception):
    """Invalid input: the message names the offending option, file or field."""


def add_budget(parser) -> None:
    from ..study.budget import DEFAULT_MAX_MEMORY_GB, DEFAULT_MAX_OUTPUT_GB

    parser.add_argument(
        "--max-memory",
        type=float,
        default=DEFAULT_MAX_MEMORY_GB,
        metavar="GB",
        help=f"refuse a job estimated to need more memory (default {DEFAULT_MAX_MEMORY_GB:g} GB)",
    )
    parser.add_argument(
        "--max-output",
        type=float,
        default=DEFAULT_MAX_OUTPUT_GB,
        metavar="GB",
        help=f"refuse a job estimated to write more (default {DEFAULT_MAX_OUTPUT_GB:g} GB)",
    )


def check_budget(args, estimate, what, advice=None) -> None:
    """Refuse ``estimate`` above --max-memory or --max-output."""
    from ..study.budget import RUN_ADVICE, BudgetError, budget_value, check

    try:
        check(
            estimate,
            budget_value(args.max_memory, "--max-memory"),
            budget_value(args.max_output, "--max-output"),
            what,
            advice or RUN_ADVICE,
        )
    except BudgetError as exc:
        raise InputError(str(exc)) from None


def add_timeout(parser) -> None:
    parser.add_argument(
        "--timeout",
        type=float,
        metavar="SECONDS",
        help="wall-clock limit: runs still going then end with status timeout",
    )


def check_timeout(args) -> None:
    if args.timeout is not None and not (math.isfinite(args.timeout) and args.timeout > 0):
        raise InputError(f"--timeout: must be a finite number of seconds > 0, got {args.timeout:g}")


def add_overwrite(parser) -> None:
    parser.add_argument(
        "--overwrite",
        action="store_true",
        help="write into a folder that holds another command's output",
    )


def add_input_cap(parser) -> None:
    parser.add_argument(
        "--max-input",
        type=float,
        default=1.0,
        metavar="MiB",
        help="largest scenario or sweep file read (default 1 MiB)",
    )


def input_cap(args) -> int:
    """--max-input in bytes (a finite number of MiB in (0, 1024])."""
    value = args.max_input
    if not (value > 0 and value <= 1024):
        raise InputError(f"--max-input: must be a number of MiB in (0, 1024], got {value}")
    return int(value * (1 << 20))


def load(path, args=None):
    """The scenario of file ``path``, read within --max-input."""
    from ..scenario.schema import ScenarioError, load_scenario

    cap = (1 << 20) if args is None else input_cap(args)
    try:
        return load_scenario(path, cap)
    except ScenarioError as exc:
        raise InputError(f"{path}: {exc}") from None


def claim(out, command, overwrite=False):
    """The lock of output folder ``out`` (:func:`prescribed.output.folders.claim_folder`)."""
    from ..output.folders import OutputFolderError, claim_folder

    try:
        return claim_folder(out, command, overwrite)
    except OutputFolderError as exc:
        raise InputError(str(exc)) from None


def out_error(out, exc: OSError) -> InputError:
    """An output folder that could not be written to, as one line."""
    return InputError(f"--out {out}: {exc.strerror or exc}")


def law_names(text: str, option: str, scenario) -> list[str]:
    """The controller kinds of a comma-separated option, each known and named once."""
    from ..control.registry import UnknownLawError, known_kinds, law_class

    names = [n.strip() for n in text.split(",")]
    if not any(names):
        raise InputError(
            f"{option}: name at least one controller; choose from "
            f"{', '.join(known_kinds())} or module:Class"
        )
    if not all(names):
        raise InputError(f"{option}: an empty name in {text!r}")
    twice = sorted({n for n in names if names.count(n) > 1})
    if twice:
        raise InputError(f"{option}: {twice[0]!r} is named twice")
    for name in names:
        try:
            law_class(name, [scenario.folder] if scenario is not None and scenario.folder else [])
        except UnknownLawError as exc:
            raise InputError(f"{option}: {name!r}: {exc}") from None
    return names


def report_faults(what: str, statuses, messages) -> int | None:
    """One line per kind of fault among the runs (the first run's message), on stderr; the
    exit code when the time limit passed."""
    for label in ("law_error", "timeout"):
        hit = [m for s, m in zip(statuses, messages, strict=True) if s == label]
        if hit:
            runs = f"{len(hit)} run{'s' if len(hit) != 1 else ''} ended {label}"
            print(f"prescribed: {what}: {runs}: {hit[0]}", file=sys.stderr)
    return EXIT_TIMEOUT if "timeout" in statuses else None
