"""Speed of the compiled simulator, as ratios against the same code run as plain Python.

The baseline is the very same loop and law executed by the interpreter
(``NUMBA_DISABLE_JIT=1`` in a subprocess, so NumPy scalar code line by line),
timed in this same run on a shorter horizon and scaled per step.

Run: ``python benchmarks/bench_simulate.py`` (``--json FILE`` to save the figures).

The batch is timed on both loops in the same run: ``FixedStep(backend="numba")``, the
scalar kernel, and the default ``"auto"``, which runs it on the lanes
(:mod:`prescribed.sim.backends.lanes`: blocks of 8 runs in vectorised C). Targets for the
lanes on 2 cores: ≥ 30 M drone-steps/s, and ≥ 0.75× the SIMD C floor below.

Targets: one 30 s, 1 kHz RK4 paper run in ≤ 15 ms after compilation and ≥ 300× the plain
loop; a batch of 1,000 at ≥ 5 M drone-steps/s; first result in a fresh process ≤ 3 s
(compiled code cached on disk).

The C floor: the paper law exported to C (``prescribed export c``) inside a plain C RK4 +
zero-order-hold loop of the same plant, reference and disturbance
(:mod:`prescribed.export.closed_loop`), built with ``-O3 -march=native``, timed in this same run:
one run recording the trajectory, and the same 1,000-run batch with OpenMP over runs on all
cores (``-fopenmp``; it computes max|z1| after ts per run, the simulator its full metrics).
Targets: the simulator's single run ≤ 1.5× the C loop's time, its batch ≥ 1.0× the C batch's
throughput.

The SIMD C floor: the lanes' own vectorised C (law, reference, disturbance and plant, blocks
of 8 runs, OpenMP over blocks) without the checks that end a run and without the metrics
(``run_lanes(..., floor=True)``), timed in the same run. Skipped without a C compiler.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import time

SETUP = """
import numpy as np
import prescribed as ps
from prescribed.scenario import packaged_scenario
from prescribed.scenario import load_scenario
sc = load_scenario(packaged_scenario("paper-ts6-accel"))
"""

BASELINE = (
    SETUP
    + """
import time
from prescribed.sim.simulate import pack, run_packed
# the first {duration} s of the 30 s run (pack, since the law's ts lies beyond this horizon)
batch = pack(sc.plant, sc.controller, sc.reference, sc.disturbance, sc.initial,
             ps.MetricSpec(deadline=6.0))
t0 = time.perf_counter()
r = run_packed(batch, {duration}, ps.FixedStep(dt=1e-3))
elapsed = time.perf_counter() - t0
assert r.statuses() == [ps.Status.OK]
print(elapsed / {steps})
"""
)

FIRST_RESULT = """
import time
t0 = time.perf_counter()
import prescribed as ps
from prescribed.scenario import packaged_scenario
from prescribed.scenario import load_scenario
r = load_scenario(packaged_scenario("paper-ts6-accel")).simulate()
assert r.statuses() == [ps.Status.OK]
print(time.perf_counter() - t0)
"""


def _python(code, **env):
    out = subprocess.run(
        [sys.executable, "-c", code],
        capture_output=True,
        text=True,
        check=True,
        env={**os.environ, **env},
    )
    return float(out.stdout.strip().splitlines()[-1])


def _c_floor(sc, x0, steps, repeat):
    """Times of the exported law in the C loop: (single run, batch), or None without cc."""
    import ctypes
    import tempfile
    from pathlib import Path

    import numpy as np

    from prescribed.control.registry import kind_of
    from prescribed.export import export_law
    from prescribed.export.build import CompileError, build
    from prescribed.export.closed_loop import loop_source

    folder = Path(tempfile.mkdtemp(prefix="prescribed-c-floor-"))
    exported = export_law(sc.controller, kind_of(sc.controller))
    exported.write(folder)
    (folder / "loop.c").write_text(loop_source(exported.prefix, sc))
    sources = [folder / f"{exported.prefix}.c", folder / "loop.c"]
    try:
        so = ctypes.CDLL(
            str(build(sources, folder / "loop.so", flags=("-O3", "-march=native", "-fopenmp")))
        )
    except CompileError as exc:
        print(f"C floor skipped: {str(exc).splitlines()[0]}")
        return None
    double_p, long_ = ctypes.c_void_p, ctypes.c_long
    so.pr_run.restype = long_
    so.pr_run.argtypes = [
        double_p,
        double_p,
        ctypes.c_double,
        long_,
        ctypes.c_double,
        double_p,
        double_p,
    ]
    so.pr_batch.argtypes = [
        double_p,
        long_,
        double_p,
        ctypes.c_double,
        long_,
        ctypes.c_double,
        double_p,
        double_p,
    ]
    params = ctypes.addressof(ctypes.c_char.in_dll(so, f"{exported.prefix}_defaults"))
    record, peak = np.zeros((steps + 1, 9)), np.zeros(1)
    start = np.ascontiguousarray(sc.initial, dtype=float).ravel()
    ts = sc.deadline or 0.0
    starts = np.ascontiguousarray(x0)
    peaks, done = np.zeros(len(x0)), np.zeros(len(x0), dtype=np.int64)

    def single():
        so.pr_run(params, start.ctypes.data, 1e-3, steps, ts, record.ctypes.data, peak.ctypes.data)

    def batch():
        so.pr_batch(
            params,
            len(x0),
            starts.ctypes.data,
            1e-3,
            steps,
            ts,
            peaks.ctypes.data,
            done.ctypes.data,
        )

    single()
    batch()
    return _best(single, repeat)[0], _best(batch, 3)[0]


def _simd_floor(sc, x0, steps):
    """Best of 3 times of the batch on the SIMD C floor (the lanes without checks/metrics)."""
    import prescribed as ps
    from prescribed.sim.backends.lanes import run_lanes
    from prescribed.sim.simulate import pack

    batch = pack(
        sc.plant,
        sc.controller,
        sc.reference,
        sc.disturbance,
        x0,
        ps.MetricSpec(deadline=sc.deadline),
    )
    method = ps.FixedStep(dt=1e-3, record_every=0)
    run_lanes(batch, steps, method, floor=True)
    return _best(lambda: run_lanes(batch, steps, method, floor=True), 3)[0]


def _best(fn, repeat):
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return min(times), statistics.median(times)


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--batch", type=int, default=1000, help="runs in the batch")
    parser.add_argument(
        "--baseline-seconds",
        type=float,
        default=1.0,
        help="simulated seconds for the interpreted baseline",
    )
    parser.add_argument("--json", help="write the figures to this file")
    args = parser.parse_args(argv)

    import numpy as np

    import prescribed as ps

    ns = {}
    exec(SETUP, ns)  # the same scenario as the subprocesses
    sc = ns["sc"]
    steps = 30_000

    def single(record_every=1):  # one run: the numba kernel (the lanes fill blocks of 8)
        return sc.simulate(method=ps.FixedStep(dt=1e-3, record_every=record_every, backend="numba"))

    single()  # compile, or load from the cache
    best_full, med_full = _best(single, 15)
    best_bare, _ = _best(lambda: single(0), 15)

    rng = np.random.default_rng(0)
    x0 = np.column_stack([rng.uniform(-1, 1, (args.batch, 3)), rng.uniform(-2, 2, (args.batch, 3))])
    x0[:, 1] *= 1.2

    def batch(backend="numba"):
        return sc.simulate(
            initial=x0, method=ps.FixedStep(dt=1e-3, record_every=0, backend=backend)
        )

    batch_result = batch()
    best_batch, _ = _best(batch, 3)
    lanes = simd_floor = None
    from prescribed.sim.backends.lanes import compiler

    if compiler() is not None:
        lane_result = batch("lanes")  # builds the lane library, or loads it from the cache
        lanes = _best(lambda: batch("lanes"), 3)[0]
        assert np.array_equal(lane_result.status, batch_result.status)
        simd_floor = _simd_floor(sc, x0, steps)

    base_steps = round(args.baseline_seconds / 1e-3)
    floor = _c_floor(sc, x0, steps, 15)

    per_step = _python(
        BASELINE.format(duration=args.baseline_seconds, steps=base_steps), NUMBA_DISABLE_JIT="1"
    )
    first = _python(FIRST_RESULT)

    figures = {
        "single_run_s": best_full,
        "single_run_median_s": med_full,
        "single_run_no_record_s": best_bare,
        "plain_python_step_s": per_step,
        "plain_python_run_s_extrapolated": per_step * steps,
        "single_speedup": per_step * steps / best_full,
        "single_drone_steps_per_s": steps / best_full,
        "batch_runs": args.batch,
        "batch_s": best_batch,
        "batch_drone_steps_per_s": args.batch * steps / best_batch,
        "batch_speedup": per_step * steps * args.batch / best_batch,
        "batch_statuses": {s.label: int(np.sum(batch_result.status == s)) for s in ps.Status},
        "first_result_fresh_process_s": first,
        "cores": os.cpu_count(),
    }
    if lanes is not None:
        figures.update(
            {
                "lanes_batch_s": lanes,
                "lanes_drone_steps_per_s": args.batch * steps / lanes,
                "lanes_over_numba": best_batch / lanes,
            }
        )
    if simd_floor is not None:
        figures.update(
            {
                "simd_floor_s": simd_floor,
                "simd_floor_drone_steps_per_s": args.batch * steps / simd_floor,
                "lanes_over_simd_floor": simd_floor / lanes,
            }
        )
    if floor is not None:
        figures.update(
            {
                "c_single_run_s": floor[0],
                "c_batch_s": floor[1],
                "single_over_c": best_full / floor[0],
                "batch_throughput_over_c": floor[1] / best_batch,
            }
        )
    print(
        f"single 30 s run, 1 kHz RK4, full trajectory : {best_full * 1e3:7.2f} ms "
        f"(median {med_full * 1e3:.2f} ms; metrics only {best_bare * 1e3:.2f} ms)"
    )
    print(
        f"same loop as plain Python (per step {per_step * 1e6:.1f} µs) : "
        f"{per_step * steps:7.2f} s  → ratio {figures['single_speedup']:,.0f}×"
    )
    print(
        f"batch of {args.batch} on the numba kernel          : {best_batch:7.3f} s  → "
        f"{figures['batch_drone_steps_per_s'] / 1e6:.2f} M drone-steps/s on "
        f"{os.cpu_count()} cores, ratio {figures['batch_speedup']:,.0f}×"
    )
    if lanes is not None:
        print(
            f"batch of {args.batch} on the lanes (8 runs per block): {lanes:7.3f} s  → "
            f"{figures['lanes_drone_steps_per_s'] / 1e6:.2f} M drone-steps/s, "
            f"{figures['lanes_over_numba']:.2f}× the numba batch (target ≥ 30 M)"
        )
    if simd_floor is not None:
        print(
            f"SIMD C floor, same lanes without checks/metrics : {simd_floor:7.3f} s  → "
            f"{figures['simd_floor_drone_steps_per_s'] / 1e6:.2f} M drone-steps/s; lanes "
            f"{figures['lanes_over_simd_floor']:.2f}× its throughput (target ≥ 0.75)"
        )
    print(f"first result in a fresh process               : {first:7.2f} s")
    if floor is not None:
        print(
            f"C floor, exported law in a C RK4 loop (-O3)    : {floor[0] * 1e3:7.2f} ms single, "
            f"{floor[1]:.3f} s batch of {args.batch} ({args.batch * steps / floor[1] / 1e6:.2f} "
            "M drone-steps/s)"
        )
        print(
            f"simulator / C: single run {figures['single_over_c']:.2f}× the C time "
            f"(target ≤ 1.5), batch {figures['batch_throughput_over_c']:.2f}× the C "
            "throughput (target ≥ 1.0)"
        )
    print(f"batch statuses: {figures['batch_statuses']}")
    if args.json:
        with open(args.json, "w", encoding="utf-8") as handle:
            json.dump(figures, handle, indent=2)
    return figures


if __name__ == "__main__":
    main()
