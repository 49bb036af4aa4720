"""``prescribed sweep``: a Monte-Carlo sweep or grid, with its certificate (a flight
sweep's: its summary)."""

from __future__ import annotations

import re
import sys
import time
from pathlib import Path

from .common import (
    EXIT_OK,
    EXIT_TIMEOUT,
    InputError,
    check_budget,
    check_timeout,
    claim,
    input_cap,
    out_error,
    report_faults,
)

_HOST = r"(?:\[[0-9A-Fa-f:.]+\]|[A-Za-z0-9](?:[A-Za-z0-9._-]*[A-Za-z0-9])?)"
_DASK_ADDRESS = re.compile(rf"(?:(?:tcp|tls|ucx)://{_HOST}:(?P<port>[0-9]{{1,5}})|inproc://\S+)")


def dask_address_ok(text: str) -> bool:
    """``local``, ``tcp|tls|ucx://host:port`` (port 1-65535) or ``inproc://…``."""
    if text == "local":
        return True
    match = _DASK_ADDRESS.fullmatch(text)
    if match is None:
        return False
    return match["port"] is None or 1 <= int(match["port"]) <= 65535


def sweep(args) -> int:
    from ..scenario.schema import ScenarioError
    from ..study.budget import sweep_estimate
    from ..study.sweep import load_sweep

    cap = input_cap(args)
    check_timeout(args)
    try:
        plan = load_sweep(args.sweep, cap)
    except ScenarioError as exc:
        raise InputError(f"{args.sweep}: {exc}") from None
    if args.workers is not None and args.workers < 1:
        raise InputError(f"--workers: must be ≥ 1, got {args.workers}")
    if args.dask is not None:
        if not dask_address_ok(args.dask):
            raise InputError(
                '--dask: must be "local" or a scheduler address such as '
                f"tcp://host:8786 (tcp, tls, ucx or inproc), got {args.dask!r}"
            )
        try:
            import distributed  # noqa: F401
        except ImportError:
            raise InputError('--dask: needs the optional extra: pip install -e ".[dask]"') from None
    check_budget(
        args,
        sweep_estimate(plan),
        f"{args.sweep}: this sweep",
        "lower runs, trajectories or chunk, or shorten the base scenario",
    )
    with claim(args.out, "sweep", args.overwrite):
        return _run(args, plan)


def _run(args, plan) -> int:
    from ..blocks.compile import BlockError
    from ..provenance import write_provenance
    from ..sim.faults import TimeLimitError, time_limit
    from ..sim.simulate import BackendError
    from ..study.certificate import write_certificate
    from ..study.flight_summary import write_summary
    from ..study.sweep_exec import SweepError, run_sweep, warm_up

    out = Path(args.out)
    plan.provenance()  # the code as it is now, before anything runs
    warm = time.perf_counter()
    warm_up(plan)  # compile or load the loop and the law, not counted in the rate
    warm = time.perf_counter() - warm
    started = time.perf_counter()
    try:
        with time_limit(args.timeout, raise_on_stop=True):  # no chunk of timed-out runs kept
            table = run_sweep(plan, out, resume=args.resume, workers=args.workers, dask=args.dask)
        elapsed = time.perf_counter() - started
        write_provenance(out, plan.provenance())
        if plan.flight:
            write_summary(table, plan, out)
        else:
            write_certificate(table, plan, out)
    except BlockError as exc:  # a law or signal written in Python raised
        raise InputError(f"{args.sweep}: controller.kind: {exc}") from None
    except SweepError as exc:
        raise InputError(str(exc)) from None
    except OSError as exc:
        raise out_error(args.out, exc) from None
    except BackendError as exc:  # backend = "lanes" for a batch the lanes cannot run
        raise InputError(f"{args.sweep}: backend: {exc}") from None
    except TimeLimitError as exc:
        print(
            f"prescribed: {args.sweep}: {exc}; the chunks done are kept: run again with "
            "--resume to finish",
            file=sys.stderr,
        )
        return EXIT_TIMEOUT
    report_faults(
        args.sweep,
        list(table["status"]),
        list(table["message"]) if "message" in table else [""] * len(table),
    )
    print(
        f"simulated in {elapsed:.1f} s ({len(table) / max(elapsed, 1e-9):.0f} runs/s, this "
        f"session; compiling or loading the code took {warm:.1f} s before that); wrote "
        f"{out / 'runs.parquet'} ({len(table)} runs) and "
        f"{out / ('summary.md' if plan.flight else 'certificate.md')}"
    )
    return EXIT_OK
