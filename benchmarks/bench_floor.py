"""The paper case against hand-written C floors, timed in the same run.

Two C programs in ``benchmarks/floor/`` write the paper case's closed loop by hand (the
kernel's paper scenario, ``paper-ts6-accel``: Euler plant, d as an acceleration, eqs. 17 and
21, 1 kHz RK4, 30 s); each exits non-zero unless the nominal run gives the paper figures
(error at ts 5.657e-08 rad, peak torque 0.4213 N·m, steady error 0.0165 rad):

- ``scalar.c``: one run, a plain scalar loop (IEEE, ``-O3 -march=native -ffp-contract=off``);
- ``vector.c``: many runs, struct of arrays, branch-free, ``-ffast-math`` with glibc's
  vector sin/cos/exp (libmvec; the ``_ZGV…`` symbols it calls are listed), OpenMP over
  blocks of 8 runs, what all runs share computed once per period.

Timed here, in this one process:

- a single 30 s run: ``scalar.c`` against ``prescribed``'s single run on the numba kernel
  (metrics only, and recording every instant);
- a batch of ``--runs`` runs from the same initial states (uniform in the claim sweep's box,
  attitude ±1 rad, pitch ±1.2 rad, rates ±2 rad/s, ``default_rng(1)``) in drone-steps/s:
  ``vector.c``; the lanes (``backend="lanes"``, metrics only, through
  ``Scenario.simulate``); the lanes' SIMD C floor (``run_lanes(..., floor=True)``: no
  checks, no metrics); the numba kernel; and the CLI sweep of the same number of runs
  (drawn by the sweep's own sampler in the same box) with its certificate, in a fresh
  process (``--no-sweep`` leaves it out).

The vector floor's statuses and metrics are compared with the lanes' run by run. Wall
times and CPU seconds (this process's threads and its children's; the vector floor's
include its nominal check, the sweep's its start-up) are the best of ``--repeat``
interleaved rounds (the single run: 3× as many rounds of 5; the numba batch and the sweep:
one run each), so that a change of load hits every contender. The CPU's model and flags,
the GCC target and the load average are printed with the table: on a shared machine the
ratios, all measured in the same run, are what to read, the CPU seconds beside the wall
times.

Run: ``python benchmarks/bench_floor.py [--runs 1000] [--repeat 2] [--no-sweep]
[--json FILE]``. Skipped without gcc.
"""

from __future__ import annotations

import argparse
import json
import os
import re
import resource
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

FLOOR = Path(__file__).resolve().parent / "floor"
STEPS = 30_000
SCALAR_FLAGS = ("-std=c99", "-O3", "-march=native", "-ffp-contract=off")
VECTOR_FLAGS = (
    "-std=gnu11",
    "-O3",
    "-march=native",
    "-mprefer-vector-width=512",
    "-ffast-math",
    "-fno-builtin-sin",
    "-fno-builtin-cos",
    "-fopenmp",
)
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
#: The figures the C floors check, as (metric name, how the project prints it).
PAPER = {"error_at_ts": "5.657e-08", "peak_torque": "0.4213", "steady_error": "0.0165"}


def cpu() -> dict:
    """The CPU's model, its vector flags and every flag (Linux' /proc/cpuinfo)."""
    text = Path("/proc/cpuinfo").read_text() if Path("/proc/cpuinfo").exists() else ""
    model = re.search(r"^model name\s*:\s*(.*)$", text, re.M)
    flags = re.search(r"^flags\s*:\s*(.*)$", text, re.M)
    every = flags.group(1).split() if flags else []
    vector = [f for f in every if f in ("sse4_2", "avx", "avx2", "fma") or f.startswith("avx512")]
    return {
        "model": model.group(1) if model else "?",
        "cores": os.cpu_count(),
        "vector_flags": vector,
        "flags": every,
    }


def gcc_target(gcc: str) -> str:
    """What ``-march=native`` resolves to, and the vector width GCC prefers for it."""
    out = subprocess.run(
        [gcc, "-march=native", "-Q", "--help=target"], capture_output=True, text=True
    ).stdout
    march = re.search(r"^\s+-march=\s+(\S+)", out, re.M)
    width = re.search(r"^\s+-mprefer-vector-width=\s+(\S+)", out, re.M)
    return (
        f"-march={march.group(1) if march else '?'} (prefers {width.group(1) if width else '?'}"
        "-bit vectors; the vector floor and the lanes ask for up to 512)"
    )


def build(gcc: str, folder: Path) -> tuple[Path, Path, list[str]]:
    """Compile both floors into ``folder``; the libmvec symbols the vector floor calls."""
    scalar, vector = folder / "scalar", folder / "vector"
    subprocess.run(
        [gcc, *SCALAR_FLAGS, str(FLOOR / "scalar.c"), "-o", str(scalar), "-lm"], check=True
    )
    subprocess.run(
        [gcc, *VECTOR_FLAGS, str(FLOOR / "vector.c"), "-o", str(vector), "-lmvec", "-lm"],
        check=True,
    )
    symbols = []
    if shutil.which("objdump"):
        dump = subprocess.run(["objdump", "-d", str(vector)], capture_output=True, text=True)
        symbols = sorted(set(re.findall(r"call\s+\S+\s+<(_ZGV\w+)@plt>", dump.stdout)))
    return scalar, vector, symbols


def run_c(command: list[str], threads: int) -> str:
    """Run a floor; its output, or exit with its message when it fails its paper check."""
    done = subprocess.run(
        command, capture_output=True, text=True, env={**os.environ, "OMP_NUM_THREADS": str(threads)}
    )
    if done.returncode != 0:
        sys.exit(
            f"{Path(command[0]).name} failed (exit {done.returncode}):\n{done.stdout}{done.stderr}"
        )
    return done.stdout


def _field(text: str, name: str) -> float:
    return float(re.search(rf"\b{name} (\S+)", text).group(1))


def _cpu() -> float:
    """CPU seconds used so far by this process (every thread) and its finished children."""
    children = resource.getrusage(resource.RUSAGE_CHILDREN)
    return time.process_time() + children.ru_utime + children.ru_stime


def _best(fn, repeat: int):
    times, out = [], None
    for _ in range(repeat):
        t0 = time.perf_counter()
        out = fn()
        times.append(time.perf_counter() - t0)
    return min(times), out


def cli_sweep(runs: int, scenario: Path) -> tuple[float, float, str]:
    """Wall time of ``prescribed sweep`` (fresh process, certificate included), its
    simulation phase (s) and the first line of its certificate table's paper row."""
    with tempfile.TemporaryDirectory() as tmp:
        sweep = Path(tmp) / "bench.toml"
        sweep.write_text(SWEEP.format(runs=runs, scenario=scenario.as_posix()))
        t0 = time.perf_counter()
        done = subprocess.run(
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
        phase = float(done.stdout.split("simulated in ")[1].split(" s")[0])
        certificate = sorted(Path(tmp, "out").rglob("certificate.md"))
        found = "certificate.md written" if certificate else "no certificate.md found"
    return wall, phase, found


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=1000, help="runs in the batch")
    parser.add_argument(
        "--repeat",
        type=int,
        default=2,
        help="rounds of the batch timings (the single run: 3× as many)",
    )
    parser.add_argument("--no-sweep", action="store_true", help="leave out the CLI sweep")
    parser.add_argument("--json", help="write the figures to this file")
    args = parser.parse_args(argv)

    gcc = os.environ.get("CC") or shutil.which("gcc")
    if gcc is None:
        print("skipped: no gcc (apt-get install gcc); the C floors need it")
        return {}

    import numpy as np

    import prescribed as ps
    from prescribed.scenario import load_scenario, packaged_scenario
    from prescribed.sim.backends.lanes import run_lanes
    from prescribed.sim.metrics import METRIC_NAMES
    from prescribed.sim.simulate import pack

    threads = os.cpu_count() or 1
    load_before = os.getloadavg()
    scenario_path = packaged_scenario("paper-ts6-accel")
    sc = load_scenario(scenario_path)
    rng = np.random.default_rng(1)
    x0 = np.column_stack(
        [
            rng.uniform([-1, -1.2, -1], [1, 1.2, 1], (args.runs, 3)),
            rng.uniform(-2, 2, (args.runs, 3)),
        ]
    )
    figures: dict = {
        "runs": args.runs,
        "steps": STEPS,
        "threads": threads,
        "cpu": cpu(),
        "gcc_target": gcc_target(gcc),
    }

    def single(record_every):
        method = ps.FixedStep(dt=1e-3, record_every=record_every, backend="numba")
        return sc.simulate(method=method)

    def batch(backend):
        method = ps.FixedStep(dt=1e-3, record_every=0, backend=backend)
        return sc.simulate(initial=x0, method=method)

    packed = pack(
        sc.plant,
        sc.controller,
        sc.reference,
        sc.disturbance,
        x0,
        ps.MetricSpec(deadline=sc.deadline),
    )
    lane_method = ps.FixedStep(dt=1e-3, record_every=0)
    single(0)  # compile, or load from the cache
    sc.simulate(initial=x0[:8], method=ps.FixedStep(record_every=0, backend="lanes"))
    run_lanes(packed, 10, lane_method, floor=True)  # build or load outside the timing
    best: dict = {}

    def keep(key, seconds, cpu_seconds=None):
        best[key] = min(best.get(key, float("inf")), seconds)
        if cpu_seconds is not None:
            cpu_key = key[: -len("_s")] + "_cpu_s"
            best[cpu_key] = min(best.get(cpu_key, float("inf")), cpu_seconds)

    def timed(key, fn):
        c0, t0 = _cpu(), time.perf_counter()
        out = fn()
        keep(key, time.perf_counter() - t0, _cpu() - c0)
        return out

    with tempfile.TemporaryDirectory(prefix="prescribed-floor-") as tmp:
        folder = Path(tmp)
        scalar, vector, symbols = build(gcc, folder)
        figures["vector_math_symbols"] = symbols
        (folder / "x0.bin").write_bytes(np.ascontiguousarray(x0, dtype="<f8").tobytes())
        # interleaved rounds, so that a change of the machine's load hits every contender
        for _ in range(3 * args.repeat):
            keep("scalar_c_single_s", _field(run_c([str(scalar), "5"], 1), "seconds"))
            keep("numba_single_s", _best(lambda: single(0), 5)[0])
            keep("numba_single_recorded_s", _best(lambda: single(1), 5)[0])
        for _ in range(args.repeat):
            c0 = _cpu()
            out = run_c(
                [
                    str(vector),
                    str(args.runs),
                    "--initial",
                    str(folder / "x0.bin"),
                    "--out",
                    str(folder / "floor.bin"),
                ],
                threads,
            )
            keep("vector_c_batch_s", _field(out, "seconds"), _cpu() - c0)  # CPU: + nominal
            lanes = timed("lanes_batch_s", lambda: batch("lanes"))
            timed("lanes_simd_floor_s", lambda: run_lanes(packed, STEPS, lane_method, floor=True))
        floor_rows = np.fromfile(folder / "floor.bin", dtype="<f8").reshape(args.runs, 4)
    numba = timed("numba_batch_s", lambda: batch("numba"))
    figures.update(best)
    if not args.no_sweep:
        c0 = _cpu()
        wall, phase, found = cli_sweep(args.runs, scenario_path)
        figures.update(
            {
                "cli_sweep_s": wall,
                "cli_sweep_cpu_s": _cpu() - c0,
                "cli_sweep_phase_s": phase,
                "cli_sweep_certificate": found,
            }
        )
    figures["load_average"] = [load_before, os.getloadavg()]

    # the vector floor against the lanes, run by run
    status = floor_rows[:, 0].astype(int)
    figures["statuses_equal"] = bool(np.array_equal(status, lanes.status)) and bool(
        np.array_equal(lanes.status, numba.status)
    )
    done = (status == 0) & (lanes.status == 0)
    differences = {}
    for column, name in enumerate(("error_at_ts", "steady_error", "peak_torque"), start=1):
        ours = lanes.metrics[done, METRIC_NAMES.index(name)]
        differences[name] = float(
            np.max(
                np.abs(floor_rows[done, column] - ours) / np.maximum(np.abs(ours), 1e-300),
                initial=0.0,
            )
        )
    figures["floor_vs_lanes_max_relative_difference"] = differences
    figures["statuses"] = {
        s.label: int(np.sum(lanes.status == s)) for s in ps.Status if np.any(lanes.status == s)
    }
    nominal = single(0).metrics[0]
    figures["numba_nominal"] = {k: float(nominal[METRIC_NAMES.index(k)]) for k in PAPER}
    _report(figures, args)
    if args.json:
        Path(args.json).write_text(json.dumps(figures, indent=2))
    return figures


def _report(f: dict, args) -> None:
    work = args.runs * STEPS
    c = f["cpu"]
    print(
        f"CPU: {c['model']}, {c['cores']} cores; vector flags: {' '.join(c['vector_flags'])}"
        f"; avx512: {'yes' if any(x.startswith('avx512') for x in c['flags']) else 'no'}"
    )
    print(f"GCC: {f['gcc_target']}")
    print(f"vector floor calls: {', '.join(f['vector_math_symbols']) or 'no libmvec symbol'}")
    print(
        f"load average before / after: {f['load_average'][0][0]:.2f} / "
        f"{f['load_average'][1][0]:.2f}"
    )
    print(
        "paper figures, nominal run: scalar and vector floors reproduced them (they exit "
        "non-zero otherwise); numba: "
        + ", ".join(f"{k} {v:.4g}" for k, v in f["numba_nominal"].items())
    )
    print()
    print("single 30 s run (1 kHz RK4, 30,000 steps)      time        vs scalar C")
    base = f["scalar_c_single_s"]
    for label, key in (
        ("scalar C floor", "scalar_c_single_s"),
        ("prescribed, numba kernel, metrics only", "numba_single_s"),
        ("prescribed, numba kernel, every row recorded", "numba_single_recorded_s"),
    ):
        print(f"  {label:44s} {f[key] * 1e3:8.2f} ms  {f[key] / base:6.2f}×")
    print()
    print(
        f"batch of {args.runs} runs, {f['threads']} threads      wall s  M drone-steps/s  "
        "floor / this    CPU s  floor / this (CPU)"
    )
    base, base_cpu = f["vector_c_batch_s"], f["vector_c_batch_cpu_s"]
    rows = [
        ("vector C floor (fast-math, libmvec)", "vector_c_batch_s"),
        ("lanes (backend='lanes', metrics)", "lanes_batch_s"),
        ("lanes' SIMD C floor (no checks/metrics)", "lanes_simd_floor_s"),
        ("numba kernel (backend='numba')", "numba_batch_s"),
    ]
    if "cli_sweep_s" in f:
        rows += [
            ("CLI sweep, fresh process, certificate", "cli_sweep_s"),
            ("  of which sampling + simulation + chunks", "cli_sweep_phase_s"),
        ]
    for label, key in rows:
        cpu_s = f.get(key[: -len("_s")] + "_cpu_s")
        cpu_text = (
            f"{cpu_s:8.2f}  {cpu_s / base_cpu:8.2f}×" if cpu_s is not None else f"{'':8s}  {'':8s} "
        )
        print(
            f"  {label:42s} {f[key]:7.2f} {work / f[key] / 1e6:9.2f}  {f[key] / base:10.2f}×"
            f" {cpu_text}"
        )
    print()
    d = f["floor_vs_lanes_max_relative_difference"]
    print(
        f"statuses {f['statuses']}; equal on the vector floor, the lanes and the kernel: "
        f"{f['statuses_equal']}"
    )
    print(
        "vector floor vs lanes, largest relative difference over completed runs: "
        + ", ".join(f"{k} {v:.1e}" for k, v in d.items())
    )
    if "cli_sweep_certificate" in f:
        print(
            f"CLI sweep: {f['cli_sweep_certificate']} (its runs drawn by the sweep's sampler "
            "in the same box)"
        )


if __name__ == "__main__":
    main()
