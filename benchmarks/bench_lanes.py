"""Every built-in law on the lanes against the numba kernel, timed in the same run.

For each kind (and the observed ``+eso`` and ``+ndo`` forms of two of them), a batch of
``--runs`` runs of the paper scenario (d as an acceleration, 1 kHz RK4, random initial
states) runs for ``--seconds`` on the kernel (``backend="numba"``) and on the lanes
(``backend="lanes"``), best of 2 each. Reported per law: drone-steps/s on both, their
ratio, whether GCC vectorised the law's lane loop (it reads the compiler's
``-fopt-info-vec`` report for ``pr_law_lanes``), and the largest relative difference of
the metrics of the runs that completed (relative to max(|value|, 1)).

Run: ``python benchmarks/bench_lanes.py [--runs 400] [--seconds 8] [--json FILE]``.
Skipped without a C compiler.
"""

from __future__ import annotations

import argparse
import json
import re
import subprocess
import tempfile
import time
from pathlib import Path

from prescribed.control.registry import BUILTIN

KINDS = (*(kind for kind in BUILTIN if kind != "none"), "backstepping+eso", "smc+ndo")


def _vectorised(batch, method) -> bool:
    """Whether GCC reports the law's lane loop (``pr_law_lanes_vector``'s loop over lanes,
    not a loop inside it) as vectorised, in the library of the batch's first run."""
    from prescribed.sim.backends.lanes import FLAGS, _key, _partitions, compiler
    from prescribed.sim.backends.lanes_source import lane_source

    key = _key(batch, method, _partitions(batch)[0][0])
    source = lane_source(*key)
    with tempfile.TemporaryDirectory() as tmp:
        c_file = Path(tmp) / "lanes.c"
        c_file.write_text(source)
        command = [
            compiler(),
            *FLAGS,
            "-c",
            str(c_file),
            "-o",
            str(Path(tmp) / "x.o"),
            "-fopt-info-vec-optimized",
        ]
        done = subprocess.run(command, capture_output=True, text=True)
    lines = source.splitlines()
    start = next(k for k, line in enumerate(lines, 1) if "void pr_law_lanes_vector(" in line)
    lane_loop = next(
        k for k, line in enumerate(lines, 1) if k > start and "for (l = 0; l < PR_W; ++l)" in line
    )
    found = {
        int(m) for m in re.findall(r"lanes\.c:(\d+):\d+: optimized: loop vectorized", done.stderr)
    }
    return lane_loop in found


def _best(fn, repeat=2):
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        out = fn()
        times.append(time.perf_counter() - t0)
    return min(times), out


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=400)
    parser.add_argument("--seconds", type=float, default=8.0)
    parser.add_argument("--json", help="write the figures to this file")
    args = parser.parse_args(argv)

    import numpy as np

    import prescribed as ps
    from prescribed.scenario import load_scenario, packaged_scenario
    from prescribed.scenario.laws import build_controller
    from prescribed.sim.backends.lanes import compiler
    from prescribed.sim.simulate import pack, run_packed

    if compiler() is None:
        print("skipped: no C compiler")
        return {}
    sc = load_scenario(packaged_scenario("paper-ts6-accel"))
    rng = np.random.default_rng(0)
    x0 = np.column_stack(
        [
            rng.uniform([-1, -1.2, -1], [1, 1.2, 1], (args.runs, 3)),
            rng.uniform(-2, 2, (args.runs, 3)),
        ]
    )
    steps = round(args.seconds / 1e-3)
    numba = ps.FixedStep(record_every=0, backend="numba")
    lanes = ps.FixedStep(record_every=0, backend="lanes")
    figures = {}
    print(
        f"{'law':18s} {'numba M/s':>10s} {'lanes M/s':>10s} {'ratio':>6s}  vectorised  "
        "max rel. difference"
    )
    for kind in KINDS:
        law = build_controller({"kind": kind}, sc.plant, sc.duration)
        batch = pack(
            sc.plant, law, sc.reference, sc.disturbance, x0, ps.MetricSpec(deadline=sc.deadline)
        )
        run_packed(batch, args.seconds, numba)  # compile, or load from the cache
        run_packed(batch, args.seconds, lanes)  # build the lane library, or load it
        t_numba, a = _best(lambda b=batch: run_packed(b, args.seconds, numba))
        t_lanes, b = _best(lambda b=batch: run_packed(b, args.seconds, lanes))
        assert np.array_equal(a.status, b.status), kind
        done = a.status == 0
        diff = np.abs(b.metrics[done] - a.metrics[done]) / np.maximum(np.abs(a.metrics[done]), 1)
        worst = float(np.nanmax(diff, initial=0.0))
        rate = args.runs * steps
        figures[kind] = {
            "numba_drone_steps_per_s": rate / t_numba,
            "lanes_drone_steps_per_s": rate / t_lanes,
            "lanes_over_numba": t_numba / t_lanes,
            "vectorised": _vectorised(batch, lanes),
            "max_relative_difference": worst,
        }
        f = figures[kind]
        print(
            f"{kind:18s} {f['numba_drone_steps_per_s'] / 1e6:10.2f} "
            f"{f['lanes_drone_steps_per_s'] / 1e6:10.2f} {f['lanes_over_numba']:6.2f}  "
            f"{'yes' if f['vectorised'] else 'no':10s}  {worst:.1e}"
        )
    if args.json:
        Path(args.json).write_text(json.dumps(figures, indent=2))
    return figures


if __name__ == "__main__":
    main()
