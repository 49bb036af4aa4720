"""Command-line interface: ``prescribed run | validate | compare | sweep | bench | tune |
reproduce | export | studio``.

Exit codes: 0 success (whatever the run's status, unless ``--strict``),
1 a run ended with a status other than ``ok`` under ``--strict``,
2 invalid input (the offending field is named; no traceback),
3 the wall-clock limit of ``--timeout`` passed, 130 interrupted (Ctrl-C).

Every command that writes takes the output folder's lock first, before any
simulation: a second writer into the same ``--out`` exits 2 naming the
holder's pid, ``--out ""`` and an ``--out`` that is a file exit 2, and the
temporaries of an earlier killed write are removed. ``compare`` removes the
per-controller subfolders of an earlier compare that it will not write
(only folders named after a controller that hold only a run's files).
"""

from __future__ import annotations

import argparse
import re
import sys
from pathlib import Path
from typing import NoReturn

EXIT_OK, EXIT_STATUS, EXIT_INPUT, EXIT_TIMEOUT, EXIT_INTERRUPTED = 0, 1, 2, 3, 130


def _fail(message: str) -> int:
    print(f"prescribed: error: {message}", file=sys.stderr)
    return EXIT_INPUT


#: Files that mark a folder as the output of each command (at its top level).
OUTPUT_MARKERS = {
    "run": ("metrics.json", "result.npz", "trajectory.csv"),
    "compare": ("comparison.md", "rates.md"),
    "sweep": ("runs.parquet", "sweep.json", "certificate.md"),
    "bench": ("leaderboard.md", "leaderboard.json", "leaderboard.html"),
    "tune": ("tuning.parquet", "best.toml"),
    "reproduce": ("summary.md", "summary.json"),
    "large-angles": ("large_angles.md", "large_angles.json"),
    "export": ("main.c",),
}


def _other_output(path: Path, command: str):
    """``(command, file)`` of another command's output found in ``path``, or None."""
    for other, markers in OUTPUT_MARKERS.items():
        if other == command:
            continue
        for name in markers:
            if (path / name).is_file() and name not in OUTPUT_MARKERS[command]:
                return other, name
    return None


def _lock_out(out, command=None, overwrite=False):
    """Check ``--out``, create it, take its lock and clear stale temporaries.

    A folder that holds another command's output (see :data:`OUTPUT_MARKERS`)
    is refused unless ``overwrite``. The lock
    (:class:`~prescribed.output.files.FolderLock`) is held until the command
    ends. Returns ``(lock, None)`` or ``(None, exit code)`` after printing one
    line.
    """
    from .output.files import FolderBusyError, FolderLock, remove_stale_temporaries

    if not str(out):
        return None, _fail("--out: must name a folder, got an empty string")
    path = Path(out)
    if path.exists() and not path.is_dir():
        return None, _fail(f"--out {out}: is a file, not a folder; choose another --out")
    found = _other_output(path, command) if command and path.is_dir() else None
    if found and not overwrite:
        return None, _fail(f"--out {out}: holds the output of `prescribed {found[0]}` "
                           f"({found[1]}); choose another --out or pass --overwrite")
    try:
        lock = FolderLock(path)
    except FolderBusyError as exc:
        return None, _fail(f"--out {out}: {exc}")
    except OSError as exc:
        return None, _fail(f"--out {out}: {exc.strerror or exc}")
    remove_stale_temporaries(path)
    return lock, None


def _add_budget(parser) -> None:
    from .study.budget import DEFAULT_MAX_MEMORY_GB, DEFAULT_MAX_OUTPUT_GB

    parser.add_argument("--max-memory", type=float, default=DEFAULT_MAX_MEMORY_GB, metavar="GB",
                        help="refuse a job estimated to need more memory "
                        f"(default {DEFAULT_MAX_MEMORY_GB:g} GB)")  # fmt: skip
    parser.add_argument("--max-output", type=float, default=DEFAULT_MAX_OUTPUT_GB, metavar="GB",
                        help="refuse a job estimated to write more "
                        f"(default {DEFAULT_MAX_OUTPUT_GB:g} GB)")  # fmt: skip


def _over_budget(args, estimate, what, advice=None):
    """Exit code 2 with one line if ``estimate`` exceeds --max-memory or --max-output."""
    from .study.budget import RUN_ADVICE, BudgetError, budget_value, check

    try:
        check(estimate, budget_value(args.max_memory, "--max-memory"),
              budget_value(args.max_output, "--max-output"), what, advice or RUN_ADVICE)
    except BudgetError as exc:
        return _fail(str(exc))
    return None


def _add_timeout(parser) -> None:
    parser.add_argument("--timeout", type=float, metavar="SECONDS",
                        help="wall-clock limit: runs still going then end with status timeout")


def _timeout_problem(args) -> str | None:
    import math

    if args.timeout is not None and not (math.isfinite(args.timeout) and args.timeout > 0):
        return f"--timeout: must be a finite number of seconds > 0, got {args.timeout:g}"
    return None


def _faults(what: str, statuses, messages) -> int | None:
    """One line per kind of fault among the runs (the first run's message), on stderr; the
    exit code when the time limit passed."""
    for label in ("law_error", "timeout"):
        hit = [m for s, m in zip(statuses, messages, strict=True) if s == label]
        if hit:
            runs = f"{len(hit)} run{'s' if len(hit) != 1 else ''} ended {label}"
            print(f"prescribed: {what}: {runs}: {hit[0]}", file=sys.stderr)
    return EXIT_TIMEOUT if "timeout" in statuses else None


def _add_overwrite(parser) -> None:
    parser.add_argument("--overwrite", action="store_true",
                        help="write into a folder that holds another command's output")


def _add_input_cap(parser) -> None:
    parser.add_argument("--max-input", type=float, default=1.0, metavar="MiB",
                        help="largest scenario or sweep file read (default 1 MiB)")


def _input_cap(args):
    """--max-input in bytes, or None after printing one line (a finite number in (0, 1024])."""
    value = args.max_input
    if not (value > 0 and value <= 1024):
        _fail(f"--max-input: must be a number of MiB in (0, 1024], got {value}")
        return None
    return int(value * (1 << 20))


def _load(path, args=None):
    from .scenario.schema import ScenarioError, load_scenario

    cap = (1 << 20) if args is None else _input_cap(args)
    if cap is None:
        return None, EXIT_INPUT
    try:
        return load_scenario(path, cap), None
    except ScenarioError as exc:
        return None, _fail(f"{path}: {exc}")


def _cmd_validate(args) -> int:
    from .study.budget import human, run_estimate

    scenario, code = _load(args.scenario, args)
    if scenario is None:
        return code
    if _is_flight(scenario):
        print(f"{args.scenario}: valid (flight, {type(scenario.controller).__name__} inside "
              f"{type(scenario.position).__name__}, {scenario.duration} s)")
        return EXIT_OK
    estimate = run_estimate(scenario)
    code = _over_budget(args, estimate, f"{args.scenario}: run")
    if code is not None:
        return code
    print(f"{args.scenario}: valid ({type(scenario.controller).__name__}, "
          f"{scenario.duration} s, {type(scenario.method).__name__}); run needs about "
          f"{human(estimate.memory)} of memory and writes about {human(estimate.output)}")
    return EXIT_OK


def _cmd_run(args) -> int:
    from .study.budget import run_estimate

    problem = _timeout_problem(args)
    if problem is not None:
        return _fail(problem)
    scenario, code = _load(args.scenario, args)
    if scenario is None:
        return code
    if _is_flight(scenario):
        return _run_flight(args, scenario)
    code = _over_budget(args, run_estimate(scenario), f"{args.scenario}: this run")
    if code is not None:
        return code
    lock, code = _lock_out(args.out, "run", args.overwrite)
    if lock is None:
        return code
    from .blocks.compile import BlockError
    from .provenance import write_provenance
    from .scenario.provenance import scenario_provenance
    from .sim.faults import time_limit

    with lock:
        record = scenario_provenance(scenario, args.scenario)  # the code about to run
        try:
            with time_limit(args.timeout):
                result = scenario.simulate()
        except BlockError as exc:  # a law or signal written in Python raised
            return _fail(f"{args.scenario}: controller.kind: {exc}")
        try:
            result.save(args.out)
            write_provenance(args.out, record)
        except OSError as exc:
            return _fail(f"--out {args.out}: {exc.strerror or exc}")
    metrics = result.metrics_of(0)
    status = metrics["status"]
    print(f"{args.scenario}: status {status}; wrote {Path(args.out) / 'trajectory.csv'}, "
          f"metrics.json, result.npz and provenance.json")  # fmt: skip
    code = _faults(args.scenario, [status], [metrics.get("message", "")])
    if code is not None:
        return code
    if args.strict and status != "ok":
        return EXIT_STATUS
    return EXIT_OK


def _is_flight(scenario) -> bool:
    from .scenario.flight import FlightScenario

    return isinstance(scenario, FlightScenario)


def _run_flight(args, scenario) -> int:
    """``run`` of a flight scenario: trajectory.csv (t, x, y, z, …), metrics.json, result.npz."""
    from .blocks.compile import BlockError
    from .provenance import provenance, write_provenance

    if args.timeout is not None:
        return _fail(f"{args.scenario}: --timeout is not supported for flight scenarios")
    lock, code = _lock_out(args.out, "run", args.overwrite)
    if lock is None:
        return code
    with lock:
        folder = Path(args.scenario).resolve().parent
        record = provenance(scenario.blocks, [], backend="numba", roots=[folder])
        try:
            result = scenario.simulate()
        except BlockError as exc:
            return _fail(f"{args.scenario}: {exc}")
        try:
            result.save(args.out)
            write_provenance(args.out, record)
        except OSError as exc:
            return _fail(f"--out {args.out}: {exc.strerror or exc}")
    status = result.status
    print(f"{args.scenario}: status {status}; position RMSE "
          f"{result.metrics['position_rmse']:.4g} m; wrote "
          f"{Path(args.out) / 'trajectory.csv'}, metrics.json, result.npz and provenance.json")
    if args.strict and status != "ok":
        return EXIT_STATUS
    return EXIT_OK


def _names(text: str, option: str, scenario):
    from .control.registry import UnknownLawError, known_kinds, law_class

    names = [n.strip() for n in text.split(",")]
    if not any(names):
        return None, _fail(f"{option}: name at least one controller; choose from "
                           f"{', '.join(known_kinds())} or module:Class")  # fmt: skip
    if not all(names):
        return None, _fail(f"{option}: an empty name in {text!r}")
    twice = sorted({n for n in names if names.count(n) > 1})
    if twice:
        return None, _fail(f"{option}: {twice[0]!r} is named twice")
    for name in names:
        try:
            law_class(name, [scenario.folder] if scenario is not None and scenario.folder else [])
        except UnknownLawError as exc:
            return None, _fail(f"{option}: {name!r}: {exc}")
    return names, None


def _rates(text: str, duration: float):
    try:
        rates = [float(r) for r in text.split(",") if r.strip()]
    except ValueError:
        return None, _fail(f"--rates: must be numbers in Hz separated by commas, got {text!r}")
    if not rates or any(not (r > 0 and r < 1e6) for r in rates):
        return None, _fail(f"--rates: each rate must be in (0, 1e6) Hz, got {text!r}")
    from .sim.simulate import TRAJECTORY_LIMIT_BYTES, step_count, trajectory_bytes

    for r in rates:
        try:
            steps = step_count(duration, 1.0 / r)
        except ValueError:
            return None, _fail(f"--rates: a period of 1/{r:g} s must divide the duration "
                               f"({duration:g} s)")  # fmt: skip
        need = trajectory_bytes(1, steps, 1)
        if need > TRAJECTORY_LIMIT_BYTES:  # refused before any rate runs
            return None, _fail(f"--rates: {r:g} Hz over {duration:g} s would record "
                               f"{need / 1e9:.2f} GB (> {TRAJECTORY_LIMIT_BYTES / 1e9:.2f} GB); "
                               "choose a lower rate or a shorter scenario")  # fmt: skip
    return rates, None


def _compare_estimate(scenario, names, rates):
    """What compare will take: every run of one controller is kept for its figures."""
    import dataclasses

    from .sim.simulate import FixedStep
    from .study.budget import Estimate, run_estimate

    if not rates:
        return run_estimate(scenario).times(len(names))
    per_controller = Estimate(0, 0)
    for r in rates:
        at_rate = dataclasses.replace(scenario, method=FixedStep(dt=1.0 / r))
        per_controller = per_controller + run_estimate(at_rate)
    return per_controller.times(len(names), keep=False)


def _cmd_compare(args) -> int:
    scenario, code = _load(args.scenario, args)
    if scenario is None:
        return code
    if _is_flight(scenario):
        return _fail(f"{args.scenario}: plant.model: compare runs attitude scenarios; fly a "
                     '"rigid-body" scenario with prescribed run')  # fmt: skip
    names, code = _names(args.controllers, "--controllers", scenario)
    if names is None:
        return code
    rates = None
    if args.rates:
        rates, code = _rates(args.rates, scenario.duration)
        if rates is None:
            return code
    what = f"compare{' --rates ' + args.rates if rates else ''} of {len(names)} controller(s)"
    advice = "choose lower rates or a shorter scenario" if rates else None
    code = _over_budget(args, _compare_estimate(scenario, names, rates), what, advice)
    if code is not None:
        return code
    lock, code = _lock_out(args.out, "compare", args.overwrite)
    if lock is None:
        return code
    with lock:
        return _compare_locked(args, scenario, names, rates)


_KEPT_FILES = {"trajectory.csv", "metrics.json", "result.npz"}


def _remove_stale_compare_folders(out: Path, written: set[str]) -> list[str]:
    """Remove the per-controller subfolders of an earlier compare that this one will not write.

    A subfolder counts as one when its name is a controller kind, or
    ``<kind>-<rate>Hz``, and it holds nothing but the files of a run
    (trajectory.csv, metrics.json, result.npz, their temporaries). Anything
    else is left alone.
    """
    import shutil

    from .control import CONTROLLERS
    from .output.files import is_temporary_name

    kinds = "|".join(re.escape(k) for k in CONTROLLERS)
    pattern = re.compile(rf"(?:{kinds})(?:-[0-9.e+]+Hz)?")
    removed = []
    for entry in sorted(out.iterdir()):
        if entry.name in written or entry.is_symlink() or not entry.is_dir():
            continue
        if not pattern.fullmatch(entry.name):
            continue
        files = list(entry.iterdir())
        if all(f.is_file() and (f.name in _KEPT_FILES or is_temporary_name(f.name))
               for f in files):  # fmt: skip
            shutil.rmtree(entry)
            removed.append(entry.name)
    return removed


def _compare_locked(args, scenario, names, rates) -> int:
    from .blocks.compile import BlockCompileError
    from .control.registry import law_class
    from .provenance import write_provenance
    from .scenario.provenance import scenario_provenance
    from .study.compare import compare, compare_rates

    out = Path(args.out)
    folders = [scenario.folder] if scenario.folder else []
    record = scenario_provenance(scenario, args.scenario,
                                 [law_class(name, folders) for name in names])  # fmt: skip
    if rates:
        written = {f"{name}-{rate:g}Hz" for name in names for rate in rates}
    else:
        written = set(names)
    try:
        removed = _remove_stale_compare_folders(out, written)
        if removed:
            print(f"removed {len(removed)} folder(s) of an earlier compare from {out}: "
                  f"{', '.join(removed)}")  # fmt: skip
        if rates:  # several controllers: one folder each, so that no table overwrites another
            from .study.compare import folder_name

            for name in names:
                where = Path(args.out) / folder_name(name) if len(names) > 1 else Path(args.out)
                compare_rates(scenario, name, rates, where)
                print(f"wrote {where / 'rates.md'}")
        else:
            compare(scenario, names, Path(args.out))
            print(f"wrote {Path(args.out) / 'comparison.md'}")
        write_provenance(out, record)
    except ValueError as exc:  # e.g. a duration that the control period does not divide
        return _fail(f"{args.scenario}: {exc}")
    except OSError as exc:
        return _fail(f"--out {args.out}: {exc.strerror or exc}")
    except (RuntimeError, BlockCompileError) as exc:  # a law that Numba cannot compile, or a
        return _fail(f"{args.scenario}: --controllers: {exc}")  # Python law that raised
    return EXIT_OK


_HOST = r"(?:\[[0-9A-Fa-f:.]+\]|[A-Za-z0-9](?:[A-Za-z0-9._-]*[A-Za-z0-9])?)"
_DASK_ADDRESS = re.compile(rf"(?:(?:tcp|tls|ucx)://{_HOST}:(?P<port>[0-9]{{1,5}})|inproc://\S+)")


def _dask_address_ok(text: str) -> bool:
    """``local``, ``tcp|tls|ucx://host:port`` (port 1-65535) or ``inproc://…``."""
    if text == "local":
        return True
    match = _DASK_ADDRESS.fullmatch(text)
    if match is None:
        return False
    return match["port"] is None or 1 <= int(match["port"]) <= 65535


def _cmd_sweep(args) -> int:
    from .scenario.schema import ScenarioError
    from .study.sweep import load_sweep

    cap = _input_cap(args)
    if cap is None:
        return EXIT_INPUT
    problem = _timeout_problem(args)
    if problem is not None:
        return _fail(problem)
    try:
        sweep = load_sweep(args.sweep, cap)
    except ScenarioError as exc:
        return _fail(f"{args.sweep}: {exc}")
    if args.workers is not None and args.workers < 1:
        return _fail(f"--workers: must be ≥ 1, got {args.workers}")
    if args.dask is not None:
        if not _dask_address_ok(args.dask):
            return _fail('--dask: must be "local" or a scheduler address such as '
                         f"tcp://host:8786 (tcp, tls, ucx or inproc), got {args.dask!r}")
        try:
            import distributed  # noqa: F401
        except ImportError:
            return _fail('--dask: needs the optional extra: pip install -e ".[dask]"')
    code = _sweep_budget(args, sweep)
    if code is not None:
        return code
    lock, code = _lock_out(args.out, "sweep", args.overwrite)
    if lock is None:
        return code
    with lock:
        return _sweep_locked(args, sweep)


def _sweep_budget(args, sweep):
    from .study.budget import sweep_estimate

    return _over_budget(args, sweep_estimate(sweep), f"{args.sweep}: this sweep",
                        "lower runs, trajectories or chunk, or shorten the base scenario")


def _load_compiled(sweep) -> None:
    """Compile (or load from the cache) what the sweep's first run needs: a one-step run."""
    import dataclasses

    from .scenario import ScenarioError
    from .sim.metrics import MetricSpec
    from .sim.simulate import Adaptive, pack, run_packed

    try:
        sc = sweep.parse(sweep.document(0)[0])
    except ScenarioError:
        return
    if isinstance(sc.method, Adaptive):
        return
    batch = pack(sc.plant, sc.controller, sc.reference, sc.disturbance, sc.initial,
                 MetricSpec(tol=sc.tol), sc.actuator, sc.sensors)  # fmt: skip
    run_packed(batch, sc.method.dt, dataclasses.replace(sc.method, record_every=0))


def _sweep_locked(args, sweep) -> int:
    import time

    from .provenance import write_provenance
    from .sim.faults import TimeLimitError, time_limit
    from .sim.simulate import BackendError
    from .study.certificate import write_certificate
    from .study.sweep_exec import SweepError, run_sweep

    out = Path(args.out)
    sweep.provenance()  # the code as it is now, before anything runs
    warm = time.perf_counter()
    from .blocks.compile import BlockError

    _load_compiled(sweep)  # compile or load the loop and the law, not counted in the rate
    warm = time.perf_counter() - warm
    started = time.perf_counter()
    try:
        with time_limit(args.timeout, raise_on_stop=True):  # no chunk of timed-out runs kept
            table = run_sweep(sweep, out, resume=args.resume, workers=args.workers,
                              dask=args.dask)  # fmt: skip
        elapsed = time.perf_counter() - started
        write_provenance(out, sweep.provenance())
        write_certificate(table, sweep, out)
        _keep_trajectories(sweep, out)
    except BlockError as exc:  # a law or signal written in Python raised
        return _fail(f"{args.sweep}: controller.kind: {exc}")
    except SweepError as exc:
        return _fail(str(exc))
    except OSError as exc:
        return _fail(f"--out {args.out}: {exc.strerror or exc}")
    except BackendError as exc:  # backend = "lanes" for a batch the lanes cannot run
        return _fail(f"{args.sweep}: backend: {exc}")
    except TimeLimitError as exc:
        print(f"prescribed: {args.sweep}: {exc}; the chunks done are kept: run again with "
              "--resume to finish", file=sys.stderr)  # fmt: skip
        return EXIT_TIMEOUT
    _faults(args.sweep, list(table["status"]),
            list(table["message"]) if "message" in table else [""] * len(table))
    print(f"simulated in {elapsed:.1f} s ({len(table) / max(elapsed, 1e-9):.0f} runs/s, this "
          f"session; compiling or loading the code took {warm:.1f} s before that); wrote "
          f"{out / 'runs.parquet'} ({len(table)} runs) and {out / 'certificate.md'}")  # fmt: skip
    return EXIT_OK


def _keep_trajectories(sweep, out: Path):
    """Re-run the first ``sweep.trajectories`` runs with full recording (deterministic)."""
    from .scenario.schema import ScenarioError
    from .sim.simulate import pack, run_packed

    for index in range(min(sweep.trajectories, sweep.total)):
        try:
            sc = sweep.parse(sweep.document(index)[0])
        except ScenarioError:
            continue
        from .sim.metrics import MetricSpec

        spec = MetricSpec(tol=sc.tol, deadline=sc.deadline)
        batch = pack(sc.plant, sc.controller, sc.reference, sc.disturbance, sc.initial, spec,
                     sc.actuator, sc.sensors, first_run=index)  # fmt: skip
        run_packed(batch, sc.duration, sc.method).save(out / "trajectories" / f"run-{index:06d}")


def _bench_tracks(text, suite):
    """The tracks --tracks names (all when None), or (None, exit code) after one line."""
    if text is None:
        return None, None
    names = [n.strip() for n in text.split(",")]
    if not all(names):
        return None, _fail(f"--tracks: an empty name in {text!r}")
    known = [t.name for t in suite.tracks]
    for name in names:
        if name not in known:
            return None, _fail(f"--tracks: unknown track {name!r}; the suite has "
                               f"{', '.join(known)}")  # fmt: skip
    return names, None


def _chosen_suite(args, runs=None, seed=None):
    """The suite of --suite with the tracks of --tracks, or (None, exit code) after one line."""
    from .scenario.schema import ScenarioError

    cap = _input_cap(args)
    if cap is None:
        return None, EXIT_INPUT
    from .bench import load_suite

    try:
        suite = load_suite(args.suite, cap).with_runs(runs, seed)
    except ScenarioError as exc:
        return None, _fail(f"--suite {args.suite}: {exc}")
    tracks, code = _bench_tracks(args.tracks, suite)
    if code is not None:
        return None, code
    if tracks is not None:
        import dataclasses

        suite = dataclasses.replace(suite, tracks=tuple(t for t in suite.tracks
                                                        if t.name in tracks))  # fmt: skip
    return suite, None


def _budget_problem(args) -> str | None:
    if args.budget is not None and args.budget < 1:
        return f"--budget: must be a whole number of evaluations ≥ 1, got {args.budget}"
    return None


def _cmd_bench(args) -> int:
    from .scenario.schema import ScenarioError
    from .study.sweep import MAX_RUNS

    if args.check is not None:
        return _bench_check(args)
    if args.laws is None or args.out is None:
        return _fail("bench: give --laws and --out (or --check CARD)")
    if args.runs is not None and not 1 <= args.runs <= MAX_RUNS:
        return _fail(f"--runs: must be an integer in [1, {MAX_RUNS}], got {args.runs}")
    if args.seed is not None and not 0 <= args.seed < 2**63:
        return _fail(f"--seed: must be an integer in [0, 2**63), got {args.seed}")
    if args.tuned != (args.budget is not None) or _budget_problem(args):
        return _fail(_budget_problem(args) or "--tuned and --budget N go together")
    if args.tuned:
        from .bench.tuning import _cma

        try:
            _cma()
        except ImportError as exc:
            return _fail(str(exc))
    suite, code = _chosen_suite(args, args.runs, args.seed)
    if suite is None:
        return code
    laws, code = _names(args.laws, "--laws", None)
    if laws is None:
        return code
    lock, code = _lock_out(args.out, "bench", args.overwrite)
    if lock is None:
        return code
    from ._compile import BlockError
    from .bench import run_bench
    from .output.files import remove_stale_temporaries

    out = Path(args.out)
    with lock:
        for law_folder in (p for p in out.iterdir() if p.is_dir() and not p.is_symlink()):
            remove_stale_temporaries(law_folder)  # a killed bench's half-written pair files
        try:
            made = run_bench(suite, laws, out, budget=args.budget)
        except BlockError as exc:  # a law written in Python raised
            return _fail(f"--laws: {exc}")
        except ScenarioError as exc:  # a law whose fields the suite's scenario refuses
            return _fail(f"--laws: {exc}")
        except OSError as exc:
            return _fail(f"--out {args.out}: {exc.strerror or exc}")
    reused = sum(len(v) for v in made["reused"].values())
    runs = len(suite.tracks) * suite.runs
    tuned = f"tuned with a budget of {args.budget} evaluations, " if args.tuned else ""
    print(f"{tuned}benched {len(laws)} law(s) on {len(suite.tracks)} track(s) of suite "
          f"{suite.title or args.suite}, {suite.runs} runs each ({runs} per law); "
          f"{reused} finished law/track pair(s) read back; wrote {out / 'leaderboard.md'}, "
          "leaderboard.html, leaderboard.json and a card.json per law")  # fmt: skip
    return EXIT_OK


def _cmd_tune(args) -> int:
    from .bench.objective import DEFAULT_PEAK_TORQUE
    from .bench.space import RangeError
    from .bench.tuning import DEFAULT_RUNS, TuneError, check_tuning
    from .control.registry import UnknownLawError
    from .scenario.schema import ScenarioError

    args.runs = DEFAULT_RUNS if args.runs is None else args.runs
    limit = DEFAULT_PEAK_TORQUE if args.peak_torque is None else args.peak_torque
    if not 1 <= args.runs <= 100_000:
        return _fail(f"--runs: must be an integer in [1, 100000], got {args.runs}")
    if not 0 <= args.seed < 2**32 - 1:
        return _fail(f"--seed: must be an integer in [0, 2**32 - 1), got {args.seed}")
    if not (limit > 0 and limit < float("inf")):
        return _fail(f"--peak-torque: must be a finite number of N·m > 0, got {limit:g}")
    problem = _budget_problem(args)
    if problem is not None:
        return _fail(problem)
    suite, code = _chosen_suite(args)
    if suite is None:
        return code
    try:
        check_tuning(args.kind, suite, args.budget, limit, args.ranges, _input_cap(args))
        from .bench.tuning import _cma

        _cma()
    except UnknownLawError as exc:
        return _fail(f"{args.kind!r}: {exc}")
    except TuneError as exc:
        return _fail(str(exc))
    except (RangeError, ScenarioError) as exc:
        return _fail(f"--ranges {args.ranges}: {exc}" if args.ranges else str(exc))
    except ImportError as exc:
        return _fail(str(exc))
    lock, code = _lock_out(args.out, "tune", args.overwrite)
    if lock is None:
        return code
    from ._compile import BlockError
    from .bench.tuning import tune

    with lock:
        try:
            made = tune(args.kind, suite, args.out, args.budget, args.runs, args.seed, limit,
                        args.ranges, max_bytes=_input_cap(args))  # fmt: skip
        except TuneError as exc:
            return _fail(f"--out {exc}")
        except (BlockError, ScenarioError) as exc:  # a law that raised, or refuses the suite
            return _fail(f"{args.kind}: {exc}")
        except OSError as exc:
            return _fail(f"--out {args.out}: {exc.strerror or exc}")
    best, out = made["best"], Path(args.out)
    print(f"tuned {args.kind}: {len(made['rows'])} evaluations ({made['reused']} read back), "
          f"objective {made['rows'][0]['objective']:.4g} at the defaults, best "
          f"{best['objective']:.4g} ({'feasible' if best['feasible'] else 'infeasible'}); "
          f"wrote {out / 'best.toml'}, tuning.parquet and convergence.png")  # fmt: skip
    return EXIT_OK


def _bench_check(args) -> int:
    import tempfile

    from ._compile import BlockError
    from .bench import check_card
    from .scenario.schema import ScenarioError

    try:
        with tempfile.TemporaryDirectory(prefix="prescribed-check-") as work:
            differences, code = check_card(args.check, work)
    except ScenarioError as exc:  # before ValueError, which it is
        return _fail(f"--check {args.check}: suite: {exc}")
    except ValueError as exc:
        return _fail(f"--check: {exc}")
    except BlockError as exc:
        return _fail(f"--check {args.check}: law: {exc}")
    except LookupError as exc:  # the law it names is no longer found
        return _fail(f"--check {args.check}: law: {exc}")
    for line in code:  # the figures decide; a change of code is said
        print(f"note: the code changed since the card: {line}")
    if not differences:
        print(f"{args.check}: every figure agrees with a rerun")
        return EXIT_OK
    for line in differences:
        print(f"differs: {line}")
    print(f"prescribed: bench --check: {len(differences)} figure(s) of {args.check} differ from "
          f"a rerun, first {differences[0]}", file=sys.stderr)  # fmt: skip
    return EXIT_STATUS


def _cmd_reproduce(args) -> int:
    from .reproduction.report import reproduce

    lock, code = _lock_out(args.out, "reproduce", args.overwrite)
    if lock is None:
        return code
    try:
        with lock:
            reproduce(Path(args.out), adaptive=not args.no_adaptive, tradeoff=not args.no_tradeoff)
    except OSError as exc:
        return _fail(f"--out {args.out}: {exc.strerror or exc}")
    print(f"wrote {Path(args.out) / 'summary.md'}")
    return EXIT_OK


#: The most initial states per set ``large-angles`` accepts.
MAX_LARGE_ANGLE_RUNS = 100_000


def _cmd_large_angles(args) -> int:
    from .reproduction.large_angles import default_laws, write_study

    if not 1 <= args.runs <= MAX_LARGE_ANGLE_RUNS:
        return _fail(f"--runs: must be an integer in [1, {MAX_LARGE_ANGLE_RUNS}], got {args.runs}")
    laws = default_laws()
    if args.controllers is not None:
        laws, code = _names(args.controllers, "--controllers", None)
        if laws is None:
            return code
    lock, code = _lock_out(args.out, "large-angles", args.overwrite)
    if lock is None:
        return code
    try:
        with lock:
            write_study(Path(args.out), runs=args.runs, laws=laws)
    except OSError as exc:
        return _fail(f"--out {args.out}: {exc.strerror or exc}")
    print(f"wrote {Path(args.out) / 'large_angles.md'}")
    return EXIT_OK


def _option_value(text: str):
    """A KEY=VALUE option's value: a TOML value (5.0, [1, 2, 3], "x"), else the bare string."""
    import tomllib

    try:
        return tomllib.loads(f"v = {text}")["v"]
    except tomllib.TOMLDecodeError:
        return text


def _textual_fields(kind: str) -> set[str]:
    """Fields of law ``kind`` whose values are text (enums, strings); empty if unknown."""
    import dataclasses
    import enum

    from .control.registry import UnknownLawError, law_class

    try:
        cls = law_class(kind, [Path.cwd()])
    except (UnknownLawError, TypeError, ImportError):
        return set()
    return {f.name for f in dataclasses.fields(cls)
            if isinstance(f.default, enum.Enum | str)}  # fmt: skip


def _export_law(args):
    """The law to export and its kind, or (None, exit code) after one line."""
    from .control.registry import kind_of

    files = [i for i in args.inputs if "=" not in i]
    pairs = [i for i in args.inputs if "=" in i]
    if args.controller is None:
        if len(files) != 1 or pairs:
            return None, _fail("export c: give one SCENARIO.toml, or --controller KIND with "
                               "KEY=VALUE options")  # fmt: skip
        scenario, code = _load(files[0], args)
        if scenario is None:
            return None, code
        return (scenario.controller, kind_of(scenario.controller)), None
    if files:
        return None, _fail(f"export c: {files[0]!r}: with --controller, give KEY=VALUE options "
                           "only (or a scenario file without --controller)")  # fmt: skip
    from .model.plant import Plant
    from .scenario.laws import build_controller
    from .scenario.schema import ScenarioError

    table = {"kind": args.controller}
    textual = _textual_fields(args.controller)
    for pair in pairs:
        key, _, value = pair.partition("=")
        key = key.strip()
        if not key or key == "kind":
            return None, _fail(f"export c: {pair!r}: must be KEY=VALUE with a field of the law")
        if key in table:
            return None, _fail(f"export c: {key} is given twice")
        parsed = _option_value(value.strip())
        # a choice such as px4_version=1.15 is text, even where TOML reads a number
        table[key] = value.strip().strip("\"'") if key in textual else parsed
    try:
        law = build_controller(table, Plant(), search=[Path.cwd()])
    except ScenarioError as exc:
        return None, _fail(f"--controller {args.controller}: {exc}")
    except (TypeError, ValueError) as exc:
        return None, _fail(f"--controller {args.controller}: {exc}")
    return (law, kind_of(law)), None


def _cmd_export(args) -> int:
    from .export import ExportError, export_law

    found, code = _export_law(args)
    if found is None:
        return code
    law, kind = found
    try:
        exported = export_law(law, kind)
    except ExportError as exc:
        return _fail(str(exc))
    lock, code = _lock_out(args.out, "export", args.overwrite)
    if lock is None:
        return code
    with lock:
        try:
            paths = exported.write(args.out)
        except OSError as exc:
            return _fail(f"--out {args.out}: {exc.strerror or exc}")
    print(f"wrote {', '.join(str(p) for p in paths)}")
    return EXIT_OK


def _cmd_studio(args) -> int:
    from .studio import missing_requirements

    missing = missing_requirements()
    if missing:
        return _fail(f"studio: needs the optional extra ({', '.join(missing)} missing): "
                     'pip install -e ".[studio]"')  # fmt: skip
    from .scenario.schema import ScenarioError
    from .studio import server
    from .studio.runs import prepare

    if not 0 <= args.port <= 65535:
        return _fail(f"--port: must be in [0, 65535], got {args.port}")
    try:
        served, initial = server.served_files(args.scenario)
        prepare({"base": {"scenario": initial}}, served)
    except ScenarioError as exc:
        return _fail(f"{args.scenario}: {exc}")
    if not server.is_loopback(args.host):
        print(f"prescribed studio: warning: --host {args.host} is not a loopback address; "
              "anyone who can reach it and sees the token (sent unencrypted) can run simulations "
              "here", file=sys.stderr)  # fmt: skip
    try:
        sock = server.bind(args.host, args.port)
    except OSError as exc:
        return _fail(f"--host {args.host} --port {args.port}: cannot listen: "
                     f"{exc.strerror or exc}")  # fmt: skip
    folder = Path(args.scenario).resolve().parent if args.scenario else Path.cwd()
    server.serve(served, initial, sock, folder)
    return EXIT_OK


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
    from . import __version__

    parser.add_argument("--version", action="version", version=f"prescribed {__version__}")
    sub = parser.add_subparsers(dest="command", required=True)

    run = sub.add_parser("run", help="simulate one scenario file")
    run.add_argument("scenario", help="scenario TOML file")
    run.add_argument("--out", required=True, help="output folder")
    run.add_argument("--strict", action="store_true", help="exit 1 unless the status is ok")
    _add_timeout(run)
    _add_budget(run)
    _add_input_cap(run)
    _add_overwrite(run)
    run.set_defaults(func=_cmd_run)

    validate = sub.add_parser("validate", help="check a scenario file")
    validate.add_argument("scenario", help="scenario TOML file")
    _add_budget(validate)
    _add_input_cap(validate)
    validate.set_defaults(func=_cmd_validate)

    comp = sub.add_parser("compare", help="run one scenario with several controllers")
    comp.add_argument("scenario", help="scenario TOML file")
    comp.add_argument("--controllers", required=True,
                      help="comma-separated kinds, e.g. paper-ppt,backstepping,px4")
    comp.add_argument("--out", required=True, help="output folder")
    comp.add_argument("--rates", help="comma-separated control rates in Hz: sweep them instead")
    _add_budget(comp)
    _add_input_cap(comp)
    _add_overwrite(comp)
    comp.set_defaults(func=_cmd_compare)

    sw = sub.add_parser("sweep", help="Monte-Carlo sweep or grid, with a certificate")
    sw.add_argument("sweep", help="sweep TOML file")
    sw.add_argument("--out", required=True, help="output folder")
    sw.add_argument("--resume", action="store_true", help="continue an interrupted sweep")
    sw.add_argument("--workers", type=int, help="threads (local) or worker processes (Dask)")
    sw.add_argument("--dask", help='"local" for a LocalCluster, or a scheduler address')
    _add_timeout(sw)
    _add_budget(sw)
    _add_input_cap(sw)
    _add_overwrite(sw)
    sw.set_defaults(func=_cmd_sweep)

    bench = sub.add_parser("bench", help="where laws stand: a suite of tracks, a leaderboard")
    bench.add_argument("--laws", help="comma-separated kinds, e.g. paper-ppt,pt-observer,"
                       "my_laws:PD")  # fmt: skip
    bench.add_argument("--out", help="output folder")
    bench.add_argument("--suite", default="standard",
                       help="a shipped suite's name (standard) or a suite TOML file")
    bench.add_argument("--tracks", help="comma-separated tracks of the suite (default: all)")
    bench.add_argument("--runs", type=int, help="runs per track (default: the suite's, 200)")
    bench.add_argument("--seed", type=int, help="root seed (default: the suite's)")
    bench.add_argument("--check", metavar="CARD",
                       help="rerun what DIR/<law>/card.json records; exit 1 naming what differs")
    bench.add_argument("--tuned", action="store_true",
                       help="tune every law alike first (see prescribed tune); needs --budget")
    bench.add_argument("--budget", type=int, help="tuning evaluations per law, with --tuned")
    _add_input_cap(bench)
    _add_overwrite(bench)
    bench.set_defaults(func=_cmd_bench)

    tune = sub.add_parser("tune", help="tune a law's declared fields by CMA-ES on a suite")
    tune.add_argument("kind", help="the law: a built-in, plugin or module:Class kind")
    tune.add_argument("--out", required=True, help="output folder (run again to resume)")
    tune.add_argument("--budget", type=int, required=True, help="evaluations, the defaults' one "
                      "included")  # fmt: skip
    tune.add_argument("--suite", default="standard",
                      help="a shipped suite's name (standard) or a suite TOML file")
    tune.add_argument("--tracks", help="comma-separated tracks of the suite (default: all)")
    tune.add_argument("--runs", type=int, help="tuning runs per track (default 20)")
    tune.add_argument("--seed", type=int, default=0, help="seed of the search (default 0)")
    tune.add_argument("--peak-torque", type=float, metavar="N·m", help="limit on the p95 peak "
                      "torque (default 1.28, the default rotors' yaw limit)")  # fmt: skip
    tune.add_argument("--ranges", metavar="FILE", help="a TOML file whose [tune] table "
                      "replaces the law's declared ranges")  # fmt: skip
    _add_input_cap(tune)
    _add_overwrite(tune)
    tune.set_defaults(func=_cmd_tune)

    reproduce = sub.add_parser("reproduce", help="reproduce the seed paper's Section IV")
    reproduce.add_argument("--out", default="paper-results", help="output folder")
    reproduce.add_argument(
        "--no-adaptive", action="store_true", help="skip the adaptive continuous-time cross-check"
    )
    reproduce.add_argument(
        "--no-tradeoff", action="store_true",
        help="skip the noise trade-off study (13 laws x 2 readings x 6 noise levels, ~40 s)",
    )
    _add_overwrite(reproduce)
    reproduce.set_defaults(func=_cmd_reproduce)

    large = sub.add_parser("large-angles", help="large initial attitudes on both plants")
    large.add_argument("--out", default="large-angles", help="output folder")
    large.add_argument("--runs", type=int, default=200, help="initial states per set (200)")
    large.add_argument("--controllers", help="comma-separated kinds (default: every built-in)")
    _add_overwrite(large)
    large.set_defaults(func=_cmd_large_angles)

    export = sub.add_parser("export", help="write a law as a self-contained C99 library")
    export.add_argument("language", choices=["c"], help="the target language (c: C99)")
    export.add_argument("inputs", nargs="*", metavar="SCENARIO.toml | KEY=VALUE",
                        help="a scenario file, or the law's fields with --controller")
    export.add_argument("--controller", metavar="KIND",
                        help="export this kind (with KEY=VALUE fields) instead of a scenario's")
    export.add_argument("--out", required=True, help="output folder")
    _add_input_cap(export)
    _add_overwrite(export)
    export.set_defaults(func=_cmd_export)

    studio = sub.add_parser("studio", help="a local page to tune a law in the browser")
    studio.add_argument("scenario", nargs="?", help="scenario TOML file to start from "
                        "(default: the shipped paper-ts6-accel)")  # fmt: skip
    studio.add_argument("--port", type=int, default=8050, help="TCP port (default 8050; 0: any "
                        "free port)")  # fmt: skip
    studio.add_argument("--host", default="127.0.0.1",
                        help="address to listen on (default 127.0.0.1, this machine only)")
    studio.set_defaults(func=_cmd_studio)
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
    from .sim.faults import AbandonedError, stop_all, wait_stopped

    try:
        return args.func(args)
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


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
