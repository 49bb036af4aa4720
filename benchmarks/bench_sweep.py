"""Throughput and memory of `prescribed sweep`, against the bare batch in the same run.

A sweep of the paper scenario (30 s, 1 kHz, RK4, d as an acceleration) with
random initial states runs through the CLI in a subprocess; its wall time,
runs/s, drone-steps/s and peak resident memory are reported. The baselines are
one call of the batch path on the same number of runs (metrics only), on the
lanes (the default, ``backend="auto"``) and on the numba kernel, so the ratio is
the cost of start-up, sampling, validation, chunked parquet output and the
certificate; and the SIMD C floor on the same runs (the lanes' vectorised C
without the checks and metrics, ``run_lanes(..., floor=True)``; skipped without a
C compiler).

Run: ``python benchmarks/bench_sweep.py [--runs 10000]``.
Targets on 2 cores: the 10,000-run sweep through the CLI, certificate included, in
≤ 15 s; peak memory under 1 GB and O(runs) (chunks of 1,000 runs).
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path

SWEEP = """
title = "benchmark: paper scenario, random initial states"
runs = {runs}
seed = 1
chunk = 1000
scenario = "{scenario}"
[vary]
"initial.attitude" = {{ uniform = [[-1.0, -1.2, -1.0], [1.0, 1.2, 1.0]] }}
"initial.rate" = {{ uniform = [[-2.0, -2.0, -2.0], [2.0, 2.0, 2.0]] }}
"""


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=10_000)
    parser.add_argument("--json", help="write the figures to this file")
    args = parser.parse_args(argv)

    import numpy as np

    import prescribed as ps
    from prescribed.scenario import load_scenario, packaged_scenario

    scenario_path = packaged_scenario("paper-ts6-accel")
    sc = load_scenario(scenario_path)
    steps = 30_000
    with tempfile.TemporaryDirectory() as tmp:
        sweep = Path(tmp) / "bench.toml"
        sweep.write_text(SWEEP.format(runs=args.runs, scenario=scenario_path.as_posix()))
        # compile (or load from the cache) outside the timing
        sc.simulate(initial=np.tile(sc.initial, (2, 1)), method=ps.FixedStep(record_every=0))
        t0 = time.perf_counter()
        proc = subprocess.run(
            [
                sys.executable,
                "-m",
                "prescribed.cli",
                "sweep",
                str(sweep),
                "--out",
                str(Path(tmp) / "out"),
            ],
            check=True,
            text=True,
            capture_output=True,
        )
        wall = time.perf_counter() - t0
        # "simulated in X s (...)": sampling, validation, simulation and chunk files only
        phase = float(proc.stdout.split("simulated in ")[1].split(" s")[0])
        peak_mb = resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss / 1024
        import pandas as pd

        table = pd.read_parquet(Path(tmp) / "out" / "runs.parquet")
    rng = np.random.default_rng(1)
    x0 = np.column_stack(
        [
            rng.uniform([-1, -1.2, -1], [1, 1.2, 1], (args.runs, 3)),
            rng.uniform(-2, 2, (args.runs, 3)),
        ]
    )
    t0 = time.perf_counter()
    sc.simulate(initial=x0, method=ps.FixedStep(record_every=0))  # the lanes, where they apply
    bare = time.perf_counter() - t0
    t0 = time.perf_counter()
    sc.simulate(initial=x0, method=ps.FixedStep(record_every=0, backend="numba"))
    bare_numba = time.perf_counter() - t0
    simd_floor = _simd_floor(sc, x0, steps)
    figures = {
        "runs": args.runs,
        "sweep_wall_s": wall,
        "sweep_runs_per_s": args.runs / wall,
        "sweep_drone_steps_per_s": args.runs * steps / wall,
        "sweep_peak_rss_mb": peak_mb,
        "sweep_phase_s": phase,
        "sweep_phase_drone_steps_per_s": args.runs * steps / phase,
        "bare_batch_s": bare,
        "bare_drone_steps_per_s": args.runs * steps / bare,
        "sweep_over_bare": wall / bare,
        "bare_numba_s": bare_numba,
        "bare_numba_drone_steps_per_s": args.runs * steps / bare_numba,
        "simd_floor_s": simd_floor,
        "statuses": table["status"].value_counts().to_dict(),
        "cores": os.cpu_count(),
    }
    print(
        f"sweep of {args.runs} runs (CLI, fresh process): {wall:7.1f} s → "
        f"{figures['sweep_runs_per_s']:.0f} runs/s, "
        f"{figures['sweep_drone_steps_per_s'] / 1e6:.2f} M drone-steps/s, "
        f"peak memory {peak_mb:.0f} MB"
    )
    print(
        f"  of which sampling + simulation + chunks    : {phase:7.1f} s → "
        f"{figures['sweep_phase_drone_steps_per_s'] / 1e6:.2f} M drone-steps/s "
        "(the rest: start-up, runs.parquet, certificate and figures)"
    )
    print(
        f"bare batch on the lanes, same runs           : {bare:7.1f} s → "
        f"{figures['bare_drone_steps_per_s'] / 1e6:.2f} M drone-steps/s "
        f"(sweep/bare = {figures['sweep_over_bare']:.2f})"
    )
    print(
        f"bare batch on the numba kernel, same runs    : {bare_numba:7.1f} s → "
        f"{figures['bare_numba_drone_steps_per_s'] / 1e6:.2f} M drone-steps/s"
    )
    if simd_floor is not None:
        print(
            f"SIMD C floor, same runs                      : {simd_floor:7.1f} s → "
            f"{args.runs * steps / simd_floor / 1e6:.2f} M drone-steps/s "
            f"(sweep/floor = {wall / simd_floor:.2f}, bare lanes/floor = "
            f"{bare / simd_floor:.2f})"
        )
    print(f"statuses: {figures['statuses']}")
    if args.json:
        Path(args.json).write_text(json.dumps(figures, indent=2))
    return figures


def _simd_floor(sc, x0, steps):
    """Seconds of one call of the SIMD C floor on ``x0`` (None without a C compiler)."""
    import prescribed as ps
    from prescribed.sim.backends.lanes import LaneError, compiler, run_lanes
    from prescribed.sim.simulate import pack

    if compiler() is None:
        return None
    batch = pack(
        sc.plant,
        sc.controller,
        sc.reference,
        sc.disturbance,
        x0,
        ps.MetricSpec(deadline=sc.deadline),
    )
    method = ps.FixedStep(dt=1e-3, record_every=0)
    try:
        run_lanes(batch, 10, method, floor=True)  # build or load outside the timing
    except LaneError as exc:
        print(f"SIMD C floor skipped: {exc}")
        return None
    t0 = time.perf_counter()
    run_lanes(batch, steps, method, floor=True)
    return time.perf_counter() - t0


if __name__ == "__main__":
    main()
