"""Cost of bringing your own law: run time against the built-in, and compile time of an edit.

1. Speed: the built-in ``backstepping`` and the same arithmetic written as a
   user law (``benchmarks/user_backstepping.py``) on a 1,000-run batch of the
   30 s, 1 kHz paper scenario, metrics only, in the same process. Target:
   user / built-in ≤ 1.3.
2. Compile latency: a fresh process imports a user law file whose source has
   just changed (a new constant, so nothing of it is cached) and simulates it.
   Reported: the law's own compile time, and the time to first result of the
   whole process. Target: ≤ 5 s of compilation per edit. The same process then
   runs a built-in law; its time shows that the loop and the built-in laws
   stayed cached (target: first result of a fresh process ≤ 2 s).

Run: ``python benchmarks/bench_user_law.py`` (``--json FILE`` to save the figures).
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

HERE = Path(__file__).resolve().parent

EDITED = """
import time
t0 = time.perf_counter()
import sys
sys.path.insert(0, {folder!r})
import prescribed as ps
from prescribed.control.law import compiled_law
from prescribed.scenario import packaged_scenario
from prescribed.scenario import load_scenario
sc = load_scenario(packaged_scenario("paper-ts6-accel"))
t_import = time.perf_counter()
from edited_law import UserBackstepping
law = UserBackstepping(c1={c1})
t1 = time.perf_counter()
compiled_law(law)
t_compile = time.perf_counter() - t1
r = ps.simulate(plant=sc.plant, controller=law, reference=sc.reference, initial=sc.initial,
                duration=sc.duration, disturbance=sc.disturbance)
assert r.statuses() == [ps.Status.OK]
t_first = time.perf_counter() - t0
t2 = time.perf_counter()
r = sc.simulate()
t_builtin = time.perf_counter() - t2
print(t_compile, t_first, t_builtin, t_import - t0)
"""


def _batch_times(batch, repeat):
    import numpy as np

    import prescribed as ps
    from prescribed.scenario import load_scenario, packaged_scenario

    sys.path.insert(0, str(HERE))
    from user_backstepping import UserBackstepping

    sc = load_scenario(packaged_scenario("paper-ts6-accel"))
    rng = np.random.default_rng(0)
    x0 = np.column_stack([rng.uniform(-1, 1, (batch, 3)), rng.uniform(-2, 2, (batch, 3))])
    laws = {"built-in backstepping": ps.Backstepping(), "user backstepping": UserBackstepping()}
    results, times = {}, {name: [] for name in laws}

    def run(law):
        return ps.simulate(
            plant=sc.plant,
            controller=law,
            reference=sc.reference,
            initial=x0,
            duration=sc.duration,
            disturbance=sc.disturbance,
            method=ps.FixedStep(record_every=0),
        )

    for name, law in laws.items():
        results[name] = run(law)  # compile or load
    for _ in range(repeat):  # interleaved, so that machine noise hits both alike
        for name, law in laws.items():
            t0 = time.perf_counter()
            run(law)
            times[name].append(time.perf_counter() - t0)
    a, b = (results[n].metrics for n in laws)
    agree = float(np.nanmax(np.abs(a - b) / np.maximum(np.abs(a), 1e-300)))
    return {name: min(t) for name, t in times.items()}, agree


def _edit_and_rerun(tries):
    source = (HERE / "user_backstepping.py").read_text(encoding="utf-8")
    out = []
    with tempfile.TemporaryDirectory() as folder:
        for i in range(tries):
            marker = f"\n# edit {time.time_ns()} {i}\nEDIT = {i}\n"
            Path(folder, "edited_law.py").write_text(source + marker, encoding="utf-8")
            code = EDITED.format(folder=folder, c1=5.0 + 0.01 * i)
            done = subprocess.run(
                [sys.executable, "-c", code],
                capture_output=True,
                text=True,
                check=True,
                env=dict(os.environ),
            )
            out.append([float(v) for v in done.stdout.split()[-4:]])
    return out


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--batch", type=int, default=1000)
    parser.add_argument("--repeat", type=int, default=3)
    parser.add_argument("--edits", type=int, default=3)
    parser.add_argument("--json")
    args = parser.parse_args(argv)
    best, agree = _batch_times(args.batch, args.repeat)
    builtin, user = best["built-in backstepping"], best["user backstepping"]
    steps = args.batch * 30_000
    print(
        f"batch of {args.batch}, built-in backstepping : {builtin:.3f} s "
        f"({steps / builtin / 1e6:.2f} M drone-steps/s)"
    )
    print(
        f"batch of {args.batch}, user backstepping     : {user:.3f} s "
        f"({steps / user / 1e6:.2f} M drone-steps/s) → ratio {user / builtin:.3f} "
        f"(metrics agree to {agree:.1e} relative)"
    )
    edits = _edit_and_rerun(args.edits)
    for compile_s, first_s, builtin_s, import_s in edits:
        print(
            f"edited user law: compile {compile_s:.2f} s, first result of the process "
            f"{first_s:.2f} s (import {import_s:.2f} s); then a built-in run {builtin_s:.3f} s"
        )
    figures = {
        "batch": args.batch,
        "builtin_s": builtin,
        "user_s": user,
        "ratio": user / builtin,
        "metrics_relative_difference": agree,
        "edits": [
            dict(
                zip(("compile_s", "first_result_s", "builtin_after_s", "import_s"), e, strict=True)
            )
            for e in edits
        ],
    }
    if args.json:
        Path(args.json).write_text(json.dumps(figures, indent=2), encoding="utf-8")
    return figures


if __name__ == "__main__":
    main()
