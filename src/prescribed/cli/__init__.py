"""Command-line interface: ``prescribed run | validate | compare | sweep | bench | tune |
reproduce | large-angles | export | studio``.

Exit codes: 0 success (whatever the run's status, unless ``--strict``),
1 a run ended with a status other than ``ok`` under ``--strict``,
2 invalid input (the offending field is named; no traceback),
3 the wall-clock limit of ``--timeout`` passed, 130 interrupted (Ctrl-C).

A command is a function of the parsed arguments that returns the exit code; bad
input is an :class:`~prescribed.cli.common.InputError`, which :func:`main` alone
prints, as one line ``prescribed: error: <message>``, and turns into exit code 2.
The commands only check options, call the library and print: every behaviour they
have is a library function (:func:`prescribed.output.folders.claim_folder` for the
output folder, :func:`prescribed.study.compare.compare_into`, …).

Every command that writes takes the output folder's lock first, before any
simulation: a second writer into the same ``--out`` exits 2 naming the
holder's pid, ``--out ""`` and an ``--out`` that is a file exit 2, and the
temporaries of an earlier killed write are removed. ``compare`` removes the
per-controller subfolders of an earlier compare that it will not write
(only folders named after a controller that hold only a run's files).
"""

from __future__ import annotations

import argparse
import sys
from typing import NoReturn

from . import bench as bench_commands
from . import export as export_commands
from . import simulate as simulate_commands
from . import studies as study_commands
from . import studio as studio_commands
from . import sweep as sweep_commands
from .common import (
    EXIT_INPUT,
    EXIT_INTERRUPTED,
    EXIT_OK,
    EXIT_STATUS,
    EXIT_TIMEOUT,
    InputError,
    add_budget,
    add_input_cap,
    add_overwrite,
    add_timeout,
)
from .sweep import dask_address_ok


class _Parser(argparse.ArgumentParser):
    """Usage mistakes end as every other input error does: one line, exit code 2."""

    def error(self, message: str):  # type: ignore[override]
        command = self.prog.removeprefix("prescribed").strip()
        where = f"{command}: " if command else ""
        hint = f"prescribed {command} --help" if command else "prescribed --help"
        print(f"prescribed: error: {where}{message} (see {hint})", file=sys.stderr)
        raise SystemExit(EXIT_INPUT)


def build_parser() -> argparse.ArgumentParser:
    """The argument parser (exposed for documentation and tests)."""
    parser = _Parser(
        prog="prescribed",
        description="Prescribed-time attitude control of quadrotors: simulate and reproduce.",
    )
    from .. import __version__

    parser.add_argument("--version", action="version", version=f"prescribed {__version__}")
    sub = parser.add_subparsers(dest="command", required=True)

    run = sub.add_parser("run", help="simulate one scenario file")
    run.add_argument("scenario", help="scenario TOML file")
    run.add_argument("--out", required=True, help="output folder")
    run.add_argument("--strict", action="store_true", help="exit 1 unless the status is ok")
    add_timeout(run)
    add_budget(run)
    add_input_cap(run)
    add_overwrite(run)
    run.set_defaults(func=simulate_commands.run)

    validate = sub.add_parser("validate", help="check a scenario file")
    validate.add_argument("scenario", help="scenario TOML file")
    add_budget(validate)
    add_input_cap(validate)
    validate.set_defaults(func=simulate_commands.validate)

    comp = sub.add_parser("compare", help="run one scenario with several controllers")
    comp.add_argument("scenario", help="scenario TOML file")
    comp.add_argument(
        "--controllers",
        required=True,
        help="comma-separated kinds, e.g. paper-ppt,backstepping,px4",
    )
    comp.add_argument("--out", required=True, help="output folder")
    comp.add_argument("--rates", help="comma-separated control rates in Hz: sweep them instead")
    add_budget(comp)
    add_input_cap(comp)
    add_overwrite(comp)
    comp.set_defaults(func=simulate_commands.compare)

    sw = sub.add_parser(
        "sweep", help="Monte-Carlo sweep or grid, with a certificate (a flight sweep: a summary)"
    )
    sw.add_argument("sweep", help="sweep TOML file")
    sw.add_argument("--out", required=True, help="output folder")
    sw.add_argument("--resume", action="store_true", help="continue an interrupted sweep")
    sw.add_argument("--workers", type=int, help="threads (local) or worker processes (Dask)")
    sw.add_argument("--dask", help='"local" for a LocalCluster, or a scheduler address')
    add_timeout(sw)
    add_budget(sw)
    add_input_cap(sw)
    add_overwrite(sw)
    sw.set_defaults(func=sweep_commands.sweep)

    bench = sub.add_parser("bench", help="where laws stand: a suite of tracks, a leaderboard")
    bench.add_argument(
        "--laws", help="comma-separated kinds, e.g. paper-ppt,pt-observer,my_laws:PD"
    )
    bench.add_argument("--out", help="output folder")
    bench.add_argument(
        "--suite",
        default="standard",
        help="a shipped suite's name (standard, or flight: laws as the inner loop of a "
        "position loop) or a suite TOML file",
    )
    bench.add_argument("--tracks", help="comma-separated tracks of the suite (default: all)")
    bench.add_argument("--runs", type=int, help="runs per track (default: the suite's, 200)")
    bench.add_argument("--seed", type=int, help="root seed (default: the suite's)")
    bench.add_argument(
        "--check",
        metavar="CARD",
        help="rerun what DIR/<law>/card.json records; exit 1 naming what differs",
    )
    bench.add_argument(
        "--tuned",
        action="store_true",
        help="tune every law alike first (see prescribed tune); needs --budget",
    )
    bench.add_argument("--budget", type=int, help="tuning evaluations per law, with --tuned")
    add_input_cap(bench)
    add_overwrite(bench)
    bench.set_defaults(func=bench_commands.bench)

    tune = sub.add_parser("tune", help="tune a law's declared fields by CMA-ES on a suite")
    tune.add_argument("kind", help="the law: a built-in, plugin or module:Class kind")
    tune.add_argument("--out", required=True, help="output folder (run again to resume)")
    tune.add_argument(
        "--budget", type=int, required=True, help="evaluations, the defaults' one included"
    )
    tune.add_argument(
        "--suite",
        default="standard",
        help="a shipped suite's name (standard) or a suite TOML file, of attitude tracks",
    )
    tune.add_argument("--tracks", help="comma-separated tracks of the suite (default: all)")
    tune.add_argument("--runs", type=int, help="tuning runs per track (default 20)")
    tune.add_argument("--seed", type=int, default=0, help="seed of the search (default 0)")
    tune.add_argument(
        "--peak-torque",
        type=float,
        metavar="N·m",
        help="limit on the p95 peak torque (default 1.28, the default rotors' yaw limit)",
    )
    tune.add_argument(
        "--ranges",
        metavar="FILE",
        help="a TOML file whose [tune] table replaces the law's declared ranges",
    )
    add_input_cap(tune)
    add_overwrite(tune)
    tune.set_defaults(func=bench_commands.tune)

    reproduce = sub.add_parser("reproduce", help="reproduce the seed paper's Section IV")
    reproduce.add_argument("--out", default="paper-results", help="output folder")
    reproduce.add_argument(
        "--no-adaptive", action="store_true", help="skip the adaptive continuous-time cross-check"
    )
    reproduce.add_argument(
        "--no-tradeoff",
        action="store_true",
        help="skip the noise trade-off study (13 laws x 2 readings x 6 noise levels, ~40 s)",
    )
    add_overwrite(reproduce)
    reproduce.set_defaults(func=study_commands.reproduce)

    large = sub.add_parser("large-angles", help="large initial attitudes on both plants")
    large.add_argument("--out", default="large-angles", help="output folder")
    large.add_argument("--runs", type=int, default=200, help="initial states per set (200)")
    large.add_argument("--controllers", help="comma-separated kinds (default: every built-in)")
    add_overwrite(large)
    large.set_defaults(func=study_commands.large_angles)

    export = sub.add_parser("export", help="write a law as a self-contained C99 library")
    export.add_argument("language", choices=["c"], help="the target language (c: C99)")
    export.add_argument(
        "inputs",
        nargs="*",
        metavar="SCENARIO.toml | KEY=VALUE",
        help="a scenario file, or the law's fields with --controller",
    )
    export.add_argument(
        "--controller",
        metavar="KIND",
        help="export this kind (with KEY=VALUE fields) instead of a scenario's",
    )
    export.add_argument("--out", required=True, help="output folder")
    add_input_cap(export)
    add_overwrite(export)
    export.set_defaults(func=export_commands.export)

    studio = sub.add_parser("studio", help="a local page to tune a law in the browser")
    studio.add_argument(
        "scenario",
        nargs="?",
        help="scenario TOML file to start from (default: the shipped paper-ts6-accel)",
    )
    studio.add_argument(
        "--port", type=int, default=8050, help="TCP port (default 8050; 0: any free port)"
    )
    studio.add_argument(
        "--host",
        default="127.0.0.1",
        help="address to listen on (default 127.0.0.1, this machine only)",
    )
    studio.set_defaults(func=studio_commands.studio)
    return parser


def main(argv=None) -> int:
    """Entry point of the ``prescribed`` console script."""
    parser = build_parser()
    args, extra = parser.parse_known_args(argv)
    if getattr(args, "command", None) == "export":  # KEY=VALUE options may follow --controller
        args.inputs += [e for e in extra if "=" in e and not e.startswith("-")]
        extra = [e for e in extra if not ("=" in e and not e.startswith("-"))]
    if extra:
        parser.error(f"unrecognized arguments: {' '.join(extra)}")
    from ..sim.faults import AbandonedError, stop_all, wait_stopped

    try:
        return args.func(args)
    except InputError as exc:
        print(f"prescribed: error: {exc}", file=sys.stderr)
        return EXIT_INPUT
    except KeyboardInterrupt:
        print("prescribed: interrupted", file=sys.stderr)
        stop_all()
        if not wait_stopped():  # a law that never returns holds a thread: leave at once
            _leave(EXIT_INTERRUPTED)
        return EXIT_INTERRUPTED
    except AbandonedError as exc:
        print(f"prescribed: {exc}; stopped", file=sys.stderr)
        _leave(EXIT_INTERRUPTED if "interrupted" in str(exc) else EXIT_TIMEOUT)


def _leave(code: int) -> NoReturn:
    """Exit now, without waiting for the threads still running compiled code."""
    import os

    sys.stdout.flush()
    sys.stderr.flush()
    os._exit(code)


__all__ = [
    "EXIT_INPUT",
    "EXIT_INTERRUPTED",
    "EXIT_OK",
    "EXIT_STATUS",
    "EXIT_TIMEOUT",
    "InputError",
    "build_parser",
    "dask_address_ok",
    "main",
]
