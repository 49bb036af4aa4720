"""What an observer costs: batch throughput of laws with and without one, in the same run.

Each law runs the same 1,000-run batch of the 30 s, 1 kHz paper scenario (d as
a torque, metrics only), interleaved and repeated, best of ``--repeat``.
Reported as drone-steps per second and as the ratio of each observed law's time
to its bare law's time.

Run: ``python benchmarks/bench_observer.py`` (``--json FILE`` to save the figures).

Target: attaching an observer costs at most 1.5× the bare law's time.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import time

import numpy as np

import prescribed as ps
from prescribed.control.registry import law_class
from prescribed.scenario import load_scenario, packaged_scenario

PAIRS = (
    ("backstepping", "backstepping+eso"),
    ("backstepping", "backstepping+ndo"),
    ("pt-scaling", "pt-observer"),
    ("fixed-time", "fixed-time+eso"),
)


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=1000)
    parser.add_argument("--repeat", type=int, default=3)
    parser.add_argument("--json")
    args = parser.parse_args(argv)
    base = load_scenario(packaged_scenario("paper-ts6"))
    base = dataclasses.replace(base, method=ps.FixedStep(dt=1e-3, record_every=0))
    rng = np.random.default_rng(0)
    x0 = np.tile(base.initial, (args.runs, 1))
    x0[:, :3] += rng.uniform(-0.2, 0.2, (args.runs, 3))
    kinds = list(dict.fromkeys(k for pair in PAIRS for k in pair))
    scenarios = {
        k: dataclasses.replace(base, controller=law_class(k)(inertia=base.plant.inertia))
        for k in kinds
    }
    for sc in scenarios.values():  # compile (or load) every law first
        sc.simulate(initial=x0[:2])
    best = {k: np.inf for k in kinds}
    for _ in range(args.repeat):
        for kind, sc in scenarios.items():
            t0 = time.perf_counter()
            sc.simulate(initial=x0)
            best[kind] = min(best[kind], time.perf_counter() - t0)
    steps = args.runs * round(base.duration / 1e-3)
    figures = {
        "throughput": {k: steps / t for k, t in best.items()},
        "ratio": {f"{b} / {a}": best[b] / best[a] for a, b in PAIRS},
    }
    for kind, rate in figures["throughput"].items():
        print(f"{kind:20s} {rate / 1e6:6.2f} M drone-steps/s")
    for pair, ratio in figures["ratio"].items():
        print(f"{pair:40s} time ratio {ratio:.2f} (target ≤ 1.5)")
    if args.json:
        with open(args.json, "w", encoding="utf-8") as fh:
            json.dump(figures, fh, indent=2)


if __name__ == "__main__":
    main()
