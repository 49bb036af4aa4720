"""``prescribed run``, ``validate`` and ``compare``: one scenario file."""

from __future__ import annotations

from pathlib import Path

from .common import (
    EXIT_OK,
    EXIT_STATUS,
    InputError,
    check_budget,
    check_timeout,
    claim,
    law_names,
    load,
    out_error,
    report_faults,
)


def _is_flight(scenario) -> bool:
    from ..scenario.flight import FlightScenario

    return isinstance(scenario, FlightScenario)


def validate(args) -> int:
    from ..study.budget import human, run_estimate

    scenario = load(args.scenario, args)
    if _is_flight(scenario):
        print(
            f"{args.scenario}: valid (flight, {type(scenario.controller).__name__} inside "
            f"{type(scenario.position).__name__}, {scenario.duration} s)"
        )
        return EXIT_OK
    estimate = run_estimate(scenario)
    check_budget(args, estimate, f"{args.scenario}: run")
    print(
        f"{args.scenario}: valid ({type(scenario.controller).__name__}, "
        f"{scenario.duration} s, {type(scenario.method).__name__}); run needs about "
        f"{human(estimate.memory)} of memory and writes about {human(estimate.output)}"
    )
    return EXIT_OK


def run(args) -> int:
    from ..blocks.compile import BlockError
    from ..provenance import write_provenance
    from ..scenario.provenance import scenario_provenance
    from ..sim.faults import time_limit
    from ..study.budget import run_estimate

    check_timeout(args)
    scenario = load(args.scenario, args)
    if _is_flight(scenario):
        return _fly(args, scenario)
    check_budget(args, run_estimate(scenario), f"{args.scenario}: this run")
    with claim(args.out, "run", args.overwrite):
        record = scenario_provenance(scenario, args.scenario)  # the code about to run
        try:
            with time_limit(args.timeout):
                result = scenario.simulate()
        except BlockError as exc:  # a law or signal written in Python raised
            raise InputError(f"{args.scenario}: controller.kind: {exc}") from None
        try:
            result.save(args.out)
            write_provenance(args.out, record)
        except OSError as exc:
            raise out_error(args.out, exc) from None
    metrics = result.metrics_of(0)
    status = metrics["status"]
    print(
        f"{args.scenario}: status {status}; wrote {Path(args.out) / 'trajectory.csv'}, "
        f"metrics.json, result.npz and provenance.json"
    )
    code = report_faults(args.scenario, [status], [metrics.get("message", "")])
    if code is not None:
        return code
    return EXIT_STATUS if args.strict and status != "ok" else EXIT_OK


def _fly(args, scenario) -> int:
    """``run`` of a flight scenario: trajectory.csv (t, x, y, z, …), metrics.json, result.npz."""
    from ..blocks.compile import BlockError
    from ..provenance import provenance, write_provenance

    if args.timeout is not None:
        raise InputError(f"{args.scenario}: --timeout is not supported for flight scenarios")
    with claim(args.out, "run", args.overwrite):
        folder = Path(args.scenario).resolve().parent
        record = provenance(scenario.blocks, [], backend="numba", roots=[folder])
        try:
            result = scenario.simulate()
        except BlockError as exc:
            raise InputError(f"{args.scenario}: {exc}") from None
        try:
            result.save(args.out)
            write_provenance(args.out, record)
        except OSError as exc:
            raise out_error(args.out, exc) from None
    status = result.status
    print(
        f"{args.scenario}: status {status}; position RMSE "
        f"{result.metrics['position_rmse']:.4g} m; wrote "
        f"{Path(args.out) / 'trajectory.csv'}, metrics.json, result.npz and provenance.json"
    )
    return EXIT_STATUS if args.strict and status != "ok" else EXIT_OK


def _rates(text: str, duration: float) -> list[float]:
    from ..sim.simulate import TRAJECTORY_LIMIT_BYTES, step_count, trajectory_bytes

    try:
        rates = [float(r) for r in text.split(",") if r.strip()]
    except ValueError:
        raise InputError(
            f"--rates: must be numbers in Hz separated by commas, got {text!r}"
        ) from None
    if not rates or any(not (r > 0 and r < 1e6) for r in rates):
        raise InputError(f"--rates: each rate must be in (0, 1e6) Hz, got {text!r}")
    for r in rates:
        try:
            steps = step_count(duration, 1.0 / r)
        except ValueError:
            raise InputError(
                f"--rates: a period of 1/{r:g} s must divide the duration ({duration:g} s)"
            ) from None
        need = trajectory_bytes(1, steps, 1)
        if need > TRAJECTORY_LIMIT_BYTES:  # refused before any rate runs
            raise InputError(
                f"--rates: {r:g} Hz over {duration:g} s would record "
                f"{need / 1e9:.2f} GB (> {TRAJECTORY_LIMIT_BYTES / 1e9:.2f} GB); "
                "choose a lower rate or a shorter scenario"
            )
    return rates


def _compare_estimate(scenario, names, rates):
    """What compare will take: every run of one controller is kept for its figures."""
    import dataclasses

    from ..sim.simulate import FixedStep
    from ..study.budget import Estimate, run_estimate

    if not rates:
        return run_estimate(scenario).times(len(names))
    per_controller = Estimate(0, 0)
    for r in rates:
        at_rate = dataclasses.replace(scenario, method=FixedStep(dt=1.0 / r))
        per_controller = per_controller + run_estimate(at_rate)
    return per_controller.times(len(names), keep=False)


def compare(args) -> int:
    from ..blocks.compile import BlockCompileError
    from ..study.compare import compare_into

    scenario = load(args.scenario, args)
    if _is_flight(scenario):
        raise InputError(
            f"{args.scenario}: plant.model: compare runs attitude scenarios; fly "
            'a "rigid-body" scenario with prescribed run'
        )
    names = law_names(args.controllers, "--controllers", scenario)
    rates = _rates(args.rates, scenario.duration) if args.rates else None
    what = f"compare{' --rates ' + args.rates if rates else ''} of {len(names)} controller(s)"
    advice = "choose lower rates or a shorter scenario" if rates else None
    check_budget(args, _compare_estimate(scenario, names, rates), what, advice)
    with claim(args.out, "compare", args.overwrite):
        try:
            done = compare_into(scenario, names, args.out, rates, args.scenario)
        except ValueError as exc:  # e.g. a duration that the control period does not divide
            raise InputError(f"{args.scenario}: {exc}") from None
        except OSError as exc:
            raise out_error(args.out, exc) from None
        except (RuntimeError, BlockCompileError) as exc:  # a law Numba cannot compile, or a
            raise InputError(f"{args.scenario}: --controllers: {exc}") from None  # law raised
    if done["removed"]:
        print(
            f"removed {len(done['removed'])} folder(s) of an earlier compare from "
            f"{args.out}: {', '.join(done['removed'])}"
        )
    for table in done["written"]:
        print(f"wrote {table}")
    return EXIT_OK
