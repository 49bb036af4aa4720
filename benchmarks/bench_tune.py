"""One tuning generation flown as one batch per track, against its candidates one by one.

``prescribed tune`` flies each generation's candidates together
(:func:`prescribed.bench.objective.evaluate`: one batch per track). This times a
generation of ``--candidates`` backstepping settings on ``--runs`` tuning runs of the
standard suite's nominal track, together and one call per candidate, after a warm-up
that compiles or loads the code, and checks that both give the same scores.

Run: ``python benchmarks/bench_tune.py [--candidates 6] [--runs 20] [--tracks nominal]``.
Target: together no slower than one by one (ratio ≤ 1).
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import time


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--candidates", type=int, default=6)
    parser.add_argument("--runs", type=int, default=20)
    parser.add_argument("--tracks", default="nominal")
    parser.add_argument("--json", help="write the figures to this file")
    args = parser.parse_args(argv)

    from prescribed.bench import load_suite
    from prescribed.bench.objective import DEFAULT_PEAK_TORQUE, evaluate

    suite = load_suite("standard")
    suite = dataclasses.replace(suite, tracks=tuple(suite.track(t) for t in args.tracks.split(",")))
    candidates = [{"c1": 2.0 + i, "c2": 5.0 + 0.5 * i} for i in range(args.candidates)]
    evaluate(suite, "backstepping", candidates[:1], 2, DEFAULT_PEAK_TORQUE)  # warm-up
    t0 = time.perf_counter()
    together = evaluate(suite, "backstepping", candidates, args.runs, DEFAULT_PEAK_TORQUE)
    t1 = time.perf_counter()
    alone = [
        evaluate(suite, "backstepping", [c], args.runs, DEFAULT_PEAK_TORQUE)[0] for c in candidates
    ]
    t2 = time.perf_counter()
    same = all(a["objective"] == b["objective"] for a, b in zip(together, alone, strict=True))
    figures = {
        "candidates": args.candidates,
        "runs": args.runs,
        "tracks": args.tracks,
        "together_s": t1 - t0,
        "one_by_one_s": t2 - t1,
        "ratio": (t1 - t0) / (t2 - t1),
        "same_scores": same,
    }
    print(json.dumps(figures, indent=2))
    if args.json:
        with open(args.json, "w", encoding="utf-8") as f:
            json.dump(figures, f, indent=2)


if __name__ == "__main__":
    main()
