"""Wall time of `prescribed bench` on the whole standard suite for one law.

The standard suite (nine tracks, 15 s runs at 1 kHz, the rotor track at a 0.5 ms
plant step and 500 Hz control) runs for one law through the CLI in a fresh
process, first to compile (or load) the code, then timed into a new folder: every
run simulated, every table, card, figure and the leaderboard written. The drone-steps
per second count the plant's control periods of every run. A second timed call
into the same folder reads every pair back (the cost of resuming a finished bench).

``--suite flight`` times the shipped flight suite instead (four 10 s flights at 1 kHz
per run index, the law the inner loop of each track's position loop); its drone-steps
are the attitude periods of every flight.

Run: ``python benchmarks/bench_bench.py [--law paper-ppt] [--runs 200] [--suite flight]``.
Target on 2 cores: the standard suite at 200 runs per track in ≤ 60 s.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path


def _bench(law: str, runs: int, out: Path, suite: str = "standard") -> float:
    t0 = time.perf_counter()
    subprocess.run(
        [
            sys.executable,
            "-m",
            "prescribed.cli",
            "bench",
            "--suite",
            suite,
            "--laws",
            law,
            "--runs",
            str(runs),
            "--out",
            str(out),
        ],
        check=True,
        capture_output=True,
        text=True,
    )
    return time.perf_counter() - t0


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--law", default="paper-ppt")
    parser.add_argument("--runs", type=int, default=200)
    parser.add_argument("--suite", default="standard", help="a shipped suite or a suite file")
    parser.add_argument("--json", help="write the figures to this file")
    args = parser.parse_args(argv)

    from prescribed.bench import load_suite
    from prescribed.bench.run import cpu
    from prescribed.control.registry import law_class

    suite = load_suite(args.suite).with_runs(args.runs)
    fields = {f.name for f in dataclasses.fields(law_class(args.law, suite.folders))}
    steps = 0
    for track in suite.tracks:
        sweep = suite.sweep(track, args.law, fields)
        scenario = sweep.parse(sweep.document(0)[0])
        step = scenario.period if sweep.flight else scenario.method.dt
        steps += round(scenario.duration / step) * suite.runs
    with tempfile.TemporaryDirectory() as tmp:
        warm = _bench(args.law, 2, Path(tmp) / "warm", args.suite)  # compile or load first
        wall = _bench(args.law, args.runs, Path(tmp) / "out", args.suite)
        resumed = _bench(args.law, args.runs, Path(tmp) / "out", args.suite)
        card = json.loads((Path(tmp) / "out" / args.law / "card.json").read_text())
    figures = {
        "suite": args.suite,
        "law": args.law,
        "runs_per_track": args.runs,
        "tracks": len(suite.tracks),
        "warm_up_s": warm,
        "bench_wall_s": wall,
        "runs_per_s": args.runs * len(suite.tracks) / wall,
        "drone_steps_per_s": steps / wall,
        "resume_all_finished_s": resumed,
        "cores": os.cpu_count(),
        "cpu": cpu(),
        "success": {t: s["success"] for t, s in card["tracks"].items()},
    }
    target = " (target ≤ 60 s on 2 cores)" if args.suite == "standard" else ""
    print(
        f"bench of {args.law} on suite {args.suite}, {len(suite.tracks)} tracks × {args.runs} "
        f"runs (CLI, fresh process): {wall:.1f} s → {figures['runs_per_s']:.0f} runs/s, "
        f"{steps / wall / 1e6:.2f} M drone-steps/s{target}"
    )
    print(f"  warm-up (2 runs per track, compiling or loading the code): {warm:.1f} s")
    print(f"  the same bench again, every pair read back: {resumed:.1f} s")
    machine = figures["cpu"]
    print(f"  CPU: {machine['model']}, {machine['cores']} cores, {' '.join(machine['simd'])}")
    if args.json:
        Path(args.json).write_text(json.dumps(figures, indent=2))
    return figures


if __name__ == "__main__":
    main()
