"""Command-line interface: ``prescribed run | validate | reproduce``.

Exit codes: 0 success (whatever the run's status, unless ``--strict``),
1 a run ended with a status other than ``ok`` under ``--strict``,
2 invalid input (the offending field is named; no traceback).
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

EXIT_OK, EXIT_STATUS, EXIT_INPUT = 0, 1, 2


def _fail(message: str) -> int:
    print(f"prescribed: error: {message}", file=sys.stderr)
    return EXIT_INPUT


def _load(path):
    from .scenario import ScenarioError, load_scenario

    try:
        return load_scenario(path), None
    except ScenarioError as exc:
        return None, _fail(f"{path}: {exc}")


def _cmd_validate(args) -> int:
    scenario, code = _load(args.scenario)
    if scenario is None:
        return code
    print(f"{args.scenario}: valid ({type(scenario.controller).__name__}, "
          f"{scenario.duration} s, {type(scenario.method).__name__})")  # fmt: skip
    return EXIT_OK


def _cmd_run(args) -> int:
    scenario, code = _load(args.scenario)
    if scenario is None:
        return code
    result = scenario.simulate()
    try:
        result.save(args.out)
    except OSError as exc:
        return _fail(f"--out {args.out}: {exc.strerror or exc}")
    metrics = result.metrics_of(0)
    status = metrics["status"]
    print(f"{args.scenario}: status {status}; wrote {Path(args.out) / 'trajectory.csv'} "
          f"and metrics.json")  # fmt: skip
    if args.strict and status != "ok":
        return EXIT_STATUS
    return EXIT_OK


def _cmd_reproduce(args) -> int:
    from .report import reproduce

    try:
        reproduce(Path(args.out), adaptive=not args.no_adaptive)
    except OSError as exc:
        return _fail(f"--out {args.out}: {exc.strerror or exc}")
    print(f"wrote {Path(args.out) / 'summary.md'}")
    return EXIT_OK


def build_parser() -> argparse.ArgumentParser:
    """The argument parser (exposed for documentation and tests)."""
    parser = argparse.ArgumentParser(
        prog="prescribed",
        description="Prescribed-time attitude control of quadrotors: simulate and reproduce.",
    )
    sub = parser.add_subparsers(dest="command", required=True)

    run = sub.add_parser("run", help="simulate one scenario file")
    run.add_argument("scenario", help="scenario TOML file")
    run.add_argument("--out", required=True, help="output folder")
    run.add_argument("--strict", action="store_true", help="exit 1 unless the status is ok")
    run.set_defaults(func=_cmd_run)

    validate = sub.add_parser("validate", help="check a scenario file")
    validate.add_argument("scenario", help="scenario TOML file")
    validate.set_defaults(func=_cmd_validate)

    reproduce = sub.add_parser("reproduce", help="reproduce the seed paper's Section IV")
    reproduce.add_argument("--out", default="paper-results", help="output folder")
    reproduce.add_argument(
        "--no-adaptive", action="store_true", help="skip the adaptive continuous-time cross-check"
    )
    reproduce.set_defaults(func=_cmd_reproduce)
    return parser


def main(argv=None) -> int:
    """Entry point of the ``prescribed`` console script."""
    args = build_parser().parse_args(argv)
    try:
        return args.func(args)
    except KeyboardInterrupt:
        print("prescribed: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
