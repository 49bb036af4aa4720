"""Wall time of `prescribed bench` on the whole standard suite for one law.

The standard suite (nine tracks, 15 s runs at 1 kHz, the rotor track at a 0.5 ms
plant step and 500 Hz control) runs for one law through the CLI in a fresh
process, first to compile (or load) the code, then timed into a new folder: every
run simulated, every table, card, figure and the leaderboard written. The drone-steps
per second count the plant's control periods of every run. A second timed call
into the same folder reads every pair back (the cost of resuming a finished bench).

Run: ``python benchmarks/bench_bench.py [--law paper-ppt] [--runs 200]``.
Target on 2 cores: the suite at 200 runs per track in ≤ 60 s.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path


def _bench(law: str, runs: int, out: Path) -> float:
    t0 = time.perf_counter()
    subprocess.run(
        [
            sys.executable,
            "-m",
            "prescribed.cli",
            "bench",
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
    parser.add_argument("--json", help="write the figures to this file")
    args = parser.parse_args(argv)

    from prescribed.bench import load_suite

    suite = load_suite("standard").with_runs(args.runs)
    steps = 0
    for track in suite.tracks:
        sweep = suite.sweep(track, args.law, ("ts",))
        scenario = sweep.parse(sweep.document(0)[0])
        steps += round(scenario.duration / scenario.method.dt) * suite.runs
    with tempfile.TemporaryDirectory() as tmp:
        warm = _bench(args.law, 2, Path(tmp) / "warm")  # compile or load outside the timing
        wall = _bench(args.law, args.runs, Path(tmp) / "out")
        resumed = _bench(args.law, args.runs, Path(tmp) / "out")
        card = json.loads((Path(tmp) / "out" / args.law / "card.json").read_text())
    figures = {
        "law": args.law,
        "runs_per_track": args.runs,
        "tracks": len(suite.tracks),
        "warm_up_s": warm,
        "bench_wall_s": wall,
        "runs_per_s": args.runs * len(suite.tracks) / wall,
        "drone_steps_per_s": steps / wall,
        "resume_all_finished_s": resumed,
        "cores": os.cpu_count(),
        "success": {t: s["success"] for t, s in card["tracks"].items()},
    }
    print(
        f"bench of {args.law}, {len(suite.tracks)} tracks × {args.runs} runs (CLI, fresh "
        f"process): {wall:.1f} s → {figures['runs_per_s']:.0f} runs/s, "
        f"{steps / wall / 1e6:.2f} M drone-steps/s (target ≤ 60 s on 2 cores)"
    )
    print(f"  warm-up (2 runs per track, compiling or loading the code): {warm:.1f} s")
    print(f"  the same bench again, every pair read back: {resumed:.1f} s")
    if args.json:
        Path(args.json).write_text(json.dumps(figures, indent=2))
    return figures


if __name__ == "__main__":
    main()
