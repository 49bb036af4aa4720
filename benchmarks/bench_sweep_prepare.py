"""Preparing a sweep's runs (sampling, validation, packing), against one bare batch call.

The shipped sweep ``paper-claim-ts6`` (initial attitude and rate uniform, a grid over how
the disturbance enters) with ``runs`` raised so that it holds ``--runs`` runs (10,000 by
default, in two cells) is prepared in one chunk by
:func:`prescribed.study.sweep.prepare_chunk`: every run drawn, validated and packed into
the records the loops read, nothing simulated. The baseline, in the same process, is
the least any preparation does: one :func:`prescribed.sim.simulate.pack` call per cell
with the same number of initial states already in an array. Best of ``--repeat``; the
1-minute load average is printed beside the times.

Run: ``python benchmarks/bench_sweep_prepare.py [--runs 10000] [--repeat 3]``.
Target on 2 cores: 10,000 runs prepared in ≤ 0.2 s.
"""

from __future__ import annotations

import argparse
import json
import os
import re
import tempfile
import time
from pathlib import Path


def _best(function, repeat: int) -> float:
    times = []
    for _ in range(repeat):
        started = time.perf_counter()
        function()
        times.append(time.perf_counter() - started)
    return min(times)


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=10_000)
    parser.add_argument("--repeat", type=int, default=3)
    parser.add_argument("--json", help="write the figures to this file")
    args = parser.parse_args(argv)

    import numpy as np

    from prescribed.sim.metrics import MetricSpec
    from prescribed.sim.simulate import pack
    from prescribed.study.sweep import load_sweep, prepare_chunk

    shipped = Path(__file__).resolve().parents[1] / "src" / "prescribed" / "sweeps"
    text = (shipped / "paper-claim-ts6.toml").read_text()
    cells = 2  # disturbance.enters: torque, acceleration
    text = re.sub(r"(?m)^runs = \d+", f"runs = {max(1, args.runs // cells)}", text)
    text = text.replace('scenario = "../', f'scenario = "{shipped.parent.as_posix()}/')
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "bench.toml"
        path.write_text(text)
        sweep = load_sweep(path)
    total = sweep.total
    prepare_chunk(sweep, 0, min(total, 8))  # compile or load the blocks outside the timing
    prepared = _best(lambda: prepare_chunk(sweep, 0, total), args.repeat)

    scenarios = [sweep.parse(sweep.document(cell * sweep.runs)[0]) for cell in range(cells)]
    states = np.tile(scenarios[0].initial, (sweep.runs, 1))

    def bare():
        for sc in scenarios:
            pack(
                sc.plant,
                sc.controller,
                sc.reference,
                sc.disturbance,
                states,
                MetricSpec(tol=sc.tol, deadline=sc.deadline),
                sc.actuator,
                sc.sensors,
            )

    baseline = _best(bare, args.repeat)
    load = os.getloadavg()[0]
    figures = {
        "runs": total,
        "prepare_s": prepared,
        "bare_pack_s": baseline,
        "ratio": prepared / baseline,
        "load_1min": load,
    }
    print(
        f"prepare {total} runs: {prepared:.3f} s; bare pack of as many states: "
        f"{baseline:.4f} s; ratio {prepared / baseline:.1f}×; load average {load:.2f}"
    )
    if args.json:
        Path(args.json).write_text(json.dumps(figures, indent=2) + "\n")
    return figures


if __name__ == "__main__":
    main()
