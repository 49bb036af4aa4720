"""Could the batch path be a Numba loop? A struct-of-arrays Numba kernel against the lanes.

The paper case (``paper-ts6-accel``: Euler plant, d as an acceleration, eqs. 17 and 21 with
the Section IV gains, 1 kHz RK4, 30 s) written as a Numba kernel the way the lanes and
``benchmarks/floor/vector.c`` are written: blocks of 8 runs, every quantity struct of
arrays (row j of a block's buffer holds quantity j of its 8 runs), one lane loop per
control period holding the law, the checks, the metrics and the four RK4 stages, what all
runs share (t, Θd, d at the stage times, the branch t < ts) computed once per period
outside it, ``prange`` over blocks. What LLVM needs to vectorise the lane loop: a constant
trip count, constant and disjoint offsets of the rows read and written (one buffer, the
period alternating between its halves: with two arrays it cannot prove that no store
aliases a load), ``error_model="numpy"`` (no ZeroDivisionError branch). Fast-math where
it changes no check: ``nsz, arcp, contract, afn, reassoc``, not ``nnan``/``ninf`` (the
divergence check needs ``isfinite``).

Timed in the same run, on the same initial states (uniform in the claim sweep's box,
``default_rng(1)``), best of ``--repeat`` interleaved rounds, in wall and in CPU seconds
(every thread of the process; the vector floor's include its nominal check):

- the Numba kernel under this interpreter's Numba (no SVML);
- the same kernel under ``--svml-python`` (a separate environment whose Numba has Intel's
  SVML, e.g. ``python3 -m venv /tmp/venv-svml61 && /tmp/venv-svml61/bin/pip install
  numba==0.61.2 "numpy<2.3" intel-cmplr-lib-rt``: Numba 0.62 and later build no SVML),
  with ``LD_LIBRARY_PATH`` set to its ``lib`` so that ``libsvml.so`` loads, and again there
  with ``NUMBA_DISABLE_INTEL_SVML=1`` (the same Numba without SVML);
- the lanes (``backend="lanes"``, metrics only, through ``Scenario.simulate``: every
  check and all 14 metrics, where the Numba kernel and the C floor keep three), and the
  lanes' SIMD C floor (``run_lanes(..., floor=True)``: the same vectorised C without the
  checks and metrics);
- the vector C floor (``benchmarks/floor/vector.c``, gcc, fast-math, libmvec).

Each Numba run first checks the nominal run's paper figures (5.657e-08 rad, 0.4213 N·m,
0.0165 rad) and that its statuses equal the lanes'; each reports whether its compiled lane
loop calls vector math (``__svml_*`` symbols, or vector registers around the calls).

Run: ``python benchmarks/bench_numba_soa.py [--runs 400] [--repeat 2]
[--svml-python /tmp/venv-svml61/bin/python] [--json FILE]``.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import re
import resource
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

W = 8  # runs per block
DT, STEPS, TS, STEADY_START = 1e-3, 30_000, 6.0, 11.0
ETA1, ETA2, C1, C2 = 1.76, 2.32, 5.0, 5.0
J0, J1, J2 = 0.039, 0.039, 0.071
HALF_PI = 1.5707963267948966
GIMBAL_LIMIT = math.pi / 2 - 0.01
OK, DIVERGED, GIMBAL_LOCK = 0, 1, 2
#: LLVM fast-math flags that leave isfinite alone (no nnan, no ninf).
FASTMATH = {"nsz", "arcp", "contract", "afn", "reassoc"}
PAPER = (
    ("error_at_ts", "%.4g", "5.657e-08"),
    ("peak_torque", "%.4g", "0.4213"),
    ("steady_error", "%.3g", "0.0165"),
)


def kernel():
    """The compiled batch: ``run(x0 (blocks, 6, W), out (blocks, 4, W), steps)``; out holds
    per run status, error_at_ts, steady_error and peak_torque."""
    from numba import njit, prange

    def make_period(before, src, dst):
        @njit(fastmath=FASTMATH, error_model="numpy")
        def period(
            buf,
            gain,
            r0,
            r1,
            r2,
            r3,
            r4,
            r5,
            r6,
            r7,
            r8,
            d00,
            d01,
            d02,
            d20,
            d21,
            d22,
            flag_ts,
            flag_st,
        ):
            """One control period of a block, from rows ``src`` to rows ``dst`` of ``buf``
            (22·W): per lane the state (rows 0-5), alive, status, error_at_ts, steady_error
            and peak_torque (rows 6-10). Constant, disjoint offsets and a constant trip
            count, so that LLVM can prove that no store of the lane loop aliases a load."""
            h = DT
            for lane in range(W):
                x0, x1, x2 = buf[src + lane], buf[src + W + lane], buf[src + 2 * W + lane]
                x3, x4 = buf[src + 3 * W + lane], buf[src + 4 * W + lane]
                x5 = buf[src + 5 * W + lane]
                s_phi, c_phi = math.sin(x0), math.cos(x0)
                s_theta, c_theta = math.sin(x1), math.cos(x1)
                sec = 1.0 / c_theta
                t_theta = s_theta * sec
                S1, S2, S7, S8 = s_phi * t_theta, c_phi * t_theta, s_phi * sec, c_phi * sec
                phi_dot = x3 + S1 * x4 + S2 * x5
                theta_dot = c_phi * x4 - s_phi * x5
                psi_dot = S7 * x4 + S8 * x5
                z0, z1, z2 = x0 - r0, x1 - r1, x2 - r2
                zd0, zd1, zd2 = phi_dot - r3, theta_dot - r4, psi_dot - r5
                if before:  # eq. (17) before ts
                    e0, e1, e2 = math.exp(-z0), math.exp(-z1), math.exp(-z2)
                    v0 = -ETA1 * (1.0 - e0) * gain + r3
                    v1 = -ETA1 * (1.0 - e1) * gain + r4
                    v2 = -ETA1 * (1.0 - e2) * gain + r5
                    vd0 = -ETA1 * e0 * zd0 * gain - ETA1 * (1.0 - e0) * gain * gain + r6
                    vd1 = -ETA1 * e1 * zd1 * gain - ETA1 * (1.0 - e1) * gain * gain + r7
                    vd2 = -ETA1 * e2 * zd2 * gain - ETA1 * (1.0 - e2) * gain * gain + r8
                    w0 = w1 = w2 = wd0 = wd1 = wd2 = 0.0
                else:  # after ts, as printed
                    v0, v1, v2, vd0, vd1, vd2 = r3, r4, r5, r6, r7, r8
                    w0, w1, w2 = -C1 * z0, -C1 * z1, -C1 * z2
                    wd0, wd1, wd2 = -C1 * zd0, -C1 * zd1, -C1 * zd2
                m12 = c_phi * c_theta * phi_dot - s_phi * s_theta * theta_dot
                m22 = -s_phi * c_theta * phi_dot - c_phi * s_theta * theta_dot
                a0 = v0 - s_theta * v2 + w0
                a1 = c_phi * v1 + s_phi * c_theta * v2 + w1
                a2 = -s_phi * v1 + c_phi * c_theta * v2 + w2
                ad0 = -c_theta * theta_dot * v2 + vd0 - s_theta * vd2 + wd0
                ad1 = -s_phi * phi_dot * v1 + m12 * v2 + c_phi * vd1 + s_phi * c_theta * vd2 + wd1
                ad2 = -c_phi * phi_dot * v1 + m22 * v2 - s_phi * vd1 + c_phi * c_theta * vd2 + wd2
                st0, st1, st2 = z0, S1 * z0 + c_phi * z1 + S7 * z2, S2 * z0 - s_phi * z1 + S8 * z2
                q0, q1, q2 = x3 - a0, x4 - a1, x5 - a2
                if before:  # eq. (21)
                    dm0 = ETA2 * (1.0 - math.exp(-q0)) * gain
                    dm1 = ETA2 * (1.0 - math.exp(-q1)) * gain
                    dm2 = ETA2 * (1.0 - math.exp(-q2)) * gain
                else:
                    dm0, dm1, dm2 = (C2 + 1.0) * q0, (C2 + 1.0) * q1, (C2 + 1.0) * q2
                tau0 = (J2 - J1) * x4 * x5 + J0 * (ad0 - st0 - dm0)
                tau1 = (J0 - J2) * x5 * x3 + J1 * (ad1 - st1 - dm1)
                tau2 = (J1 - J0) * x3 * x4 + J2 * (ad2 - st2 - dm2)
                # checks and metrics
                finite = (
                    math.isfinite(x0)
                    & math.isfinite(x1)
                    & math.isfinite(x2)
                    & math.isfinite(x3)
                    & math.isfinite(x4)
                    & math.isfinite(x5)
                    & math.isfinite(tau0)
                    & math.isfinite(tau1)
                    & math.isfinite(tau2)
                )
                was_alive = buf[src + 6 * W + lane] != 0.0
                ok = was_alive & finite
                e = max(abs(z0), abs(z1), abs(z2))
                big = max(abs(tau0), abs(tau1), abs(tau2))
                at_ts, steady = buf[src + 8 * W + lane], buf[src + 9 * W + lane]
                peak = buf[src + 10 * W + lane]
                buf[dst + 8 * W + lane] = e if ok & flag_ts else at_ts
                buf[dst + 9 * W + lane] = max(steady, e) if ok & flag_st else steady
                buf[dst + 10 * W + lane] = max(peak, big) if ok else peak
                gimbal = ok & (abs(x1) > GIMBAL_LIMIT)
                code = DIVERGED if was_alive & (not ok) else buf[src + 7 * W + lane]
                buf[dst + 7 * W + lane] = GIMBAL_LOCK if gimbal else code
                go_on = ok & (not gimbal)
                buf[dst + 6 * W + lane] = 1.0 if go_on else 0.0
                if not go_on:  # park a stopped lane at rest at the origin
                    x0 = x1 = x2 = x3 = x4 = x5 = tau0 = tau1 = tau2 = 0.0
                # classic RK4 over [t, t + h], torque held
                ys = (x0, x1, x2, x3, x4, x5)
                k1 = _plant(ys, tau0, tau1, tau2, d00, d20)
                k2 = _plant(_axpy(ys, 0.5 * h, k1), tau0, tau1, tau2, d01, d21)
                k3 = _plant(_axpy(ys, 0.5 * h, k2), tau0, tau1, tau2, d01, d21)
                k4 = _plant(_axpy(ys, h, k3), tau0, tau1, tau2, d02, d22)
                for j in range(6):
                    buf[dst + j * W + lane] = ys[j] + h / 6 * (k1[j] + 2 * (k2[j] + k3[j]) + k4[j])

        return period

    import numpy as np

    @njit(fastmath=FASTMATH, error_model="numpy", inline="always")
    def _axpy(ys, a, k):
        return (
            ys[0] + a * k[0],
            ys[1] + a * k[1],
            ys[2] + a * k[2],
            ys[3] + a * k[3],
            ys[4] + a * k[4],
            ys[5] + a * k[5],
        )

    @njit(fastmath=FASTMATH, error_model="numpy", inline="always")
    def _plant(ys, tau0, tau1, tau2, d0, d2):
        """Eq. (1): (Θ̇, ω̇) at ys with the torque held and B d = (d0, 0, d2)."""
        p, q, r = ys[3], ys[4], ys[5]
        s_phi, c_phi = math.sin(ys[0]), math.cos(ys[0])
        sec = 1.0 / math.cos(ys[1])
        t_theta = math.sin(ys[1]) * sec
        return (
            p + s_phi * t_theta * q + c_phi * t_theta * r,
            c_phi * q - s_phi * r,
            s_phi * sec * q + c_phi * sec * r,
            (tau0 - (J2 - J1) * q * r) / J0 + d0,
            (tau1 - (J0 - J2) * r * p) / J1,
            (tau2 - (J1 - J0) * p * q) / J2 + d2,
        )

    rows = 11 * W
    before_even, before_odd = make_period(True, 0, rows), make_period(True, rows, 0)
    after_even, after_odd = make_period(False, 0, rows), make_period(False, rows, 0)

    @njit(fastmath=FASTMATH, error_model="numpy", parallel=True)
    def run(x0, out, steps):
        k_ts = 0
        while k_ts * DT < TS:
            k_ts += 1
        k_steady = 0
        while k_steady * DT < STEADY_START:
            k_steady += 1
        for b in prange(x0.shape[0]):
            buf = np.zeros(2 * rows)
            buf[: 6 * W] = x0[b].ravel()
            buf[6 * W : 7 * W] = 1.0
            buf[8 * W : 10 * W] = -1.0
            for k in range(steps + 1):
                t = k * DT
                s0, c0 = math.sin(t), math.cos(t)
                s1, c1 = math.sin(t + HALF_PI), math.cos(t + HALF_PI)
                d00, d20 = -0.5 * math.sin(t + HALF_PI), -0.5 * math.sin(t)
                d01, d21 = -0.5 * math.sin(t + 0.5 * DT + HALF_PI), -0.5 * math.sin(t + 0.5 * DT)
                d02, d22 = -0.5 * math.sin(t + DT + HALF_PI), -0.5 * math.sin(t + DT)
                gain = 1.0 / (TS - t) if t < TS else 0.0
                r0, r1, r3, r4 = 0.3 * s0, 0.3 * s1, 0.3 * c0, 0.3 * c1
                r6, r7 = -0.3 * s0, -0.3 * s1
                flag_ts, flag_st = k == k_ts, k >= k_steady
                if t < TS and k % 2 == 0:
                    before_even(
                        buf,
                        gain,
                        r0,
                        r1,
                        0.0,
                        r3,
                        r4,
                        0.0,
                        r6,
                        r7,
                        0.0,
                        d00,
                        d01,
                        d02,
                        d20,
                        d21,
                        d22,
                        flag_ts,
                        flag_st,
                    )
                elif t < TS:
                    before_odd(
                        buf,
                        gain,
                        r0,
                        r1,
                        0.0,
                        r3,
                        r4,
                        0.0,
                        r6,
                        r7,
                        0.0,
                        d00,
                        d01,
                        d02,
                        d20,
                        d21,
                        d22,
                        flag_ts,
                        flag_st,
                    )
                elif k % 2 == 0:
                    after_even(
                        buf,
                        gain,
                        r0,
                        r1,
                        0.0,
                        r3,
                        r4,
                        0.0,
                        r6,
                        r7,
                        0.0,
                        d00,
                        d01,
                        d02,
                        d20,
                        d21,
                        d22,
                        flag_ts,
                        flag_st,
                    )
                else:
                    after_odd(
                        buf,
                        gain,
                        r0,
                        r1,
                        0.0,
                        r3,
                        r4,
                        0.0,
                        r6,
                        r7,
                        0.0,
                        d00,
                        d01,
                        d02,
                        d20,
                        d21,
                        d22,
                        flag_ts,
                        flag_st,
                    )
            last = rows if (steps + 1) % 2 == 1 else 0  # where the last period wrote
            for r in range(4):
                for lane in range(W):
                    out[b, r, lane] = buf[last + (7 + r) * W + lane]

    return run, (before_even, before_odd, after_even, after_odd)


def _blocks(x0):
    import numpy as np

    n = len(x0)
    blocks = -(-n // W)
    padded = np.tile(np.array([0.3, 0.2, -0.4, 0.0, 0.0, 0.0]), (blocks * W, 1))
    padded[:n] = x0
    return np.ascontiguousarray(padded.reshape(blocks, W, 6).transpose(0, 2, 1))


def worker(x0_file: str, out_file: str) -> None:
    """Compile, check the paper figures, then time the batch in ``x0_file`` once per line
    ``run`` read from stdin (one JSON line each); at ``quit`` save the rows and print what
    was compiled (JSON)."""
    import numba
    import numpy as np

    run, periods = kernel()
    nominal = _blocks(np.array([[0.3, 0.2, -0.4, 0.0, 0.0, 0.0]]))
    out = np.empty((1, 4, W))
    t0 = time.perf_counter()
    run(nominal, out, STEPS)
    compile_s = time.perf_counter() - t0
    figures = {
        "error_at_ts": out[0, 1, 0],
        "steady_error": out[0, 2, 0],
        "peak_torque": out[0, 3, 0],
    }
    reproduced = out[0, 0, 0] == OK and all(
        fmt % figures[name] == text for name, fmt, text in PAPER
    )
    x0 = np.load(x0_file)
    blocks = _blocks(x0)
    result = np.empty((len(blocks), 4, W))
    print(json.dumps({"ready": True}), flush=True)
    for line in sys.stdin:
        if line.strip() != "run":
            break
        c0, t0 = time.process_time(), time.perf_counter()
        run(blocks, result, STEPS)
        print(
            json.dumps({"seconds": time.perf_counter() - t0, "cpu_s": time.process_time() - c0}),
            flush=True,
        )
    np.save(out_file, result.transpose(0, 2, 1).reshape(-1, 4)[: len(x0)])
    asm = "".join(p.inspect_asm(p.signatures[0]) for p in periods)
    print(
        json.dumps(
            {
                "numba": numba.__version__,
                "svml": bool(numba.config.USING_SVML),
                "compile_and_nominal_s": compile_s,
                "paper_figures_reproduced": bool(reproduced),
                "nominal": figures,
                "svml_calls": sorted(set(re.findall(r"__svml_\w+", asm))),
                "ymm_operands": len(re.findall(r"%ymm", asm)),
                "threads": numba.get_num_threads(),
            }
        ),
        flush=True,
    )


class _Worker:
    """A worker process (see :func:`worker`) under ``python`` with ``env`` added."""

    def __init__(self, python, env, x0_file, out_file):
        self.out_file = out_file
        self.proc = subprocess.Popen(
            [python, __file__, "--worker", x0_file, out_file],
            stdin=subprocess.PIPE,
            stdout=subprocess.PIPE,
            text=True,
            env={**os.environ, **env},
        )

    def _reply(self):
        line = self.proc.stdout.readline()
        if not line:
            raise RuntimeError(f"worker {self.proc.args[0]} ended (exit {self.proc.wait()})")
        return json.loads(line)

    def ready(self):
        return self._reply()

    def time(self) -> tuple[float, float]:
        """Wall and CPU seconds of one batch."""
        self.proc.stdin.write("run\n")
        self.proc.stdin.flush()
        reply = self._reply()
        return reply["seconds"], reply["cpu_s"]

    def finish(self) -> dict:
        self.proc.stdin.write("quit\n")
        self.proc.stdin.flush()
        info = self._reply()
        self.proc.wait()
        return info


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=400)
    parser.add_argument("--repeat", type=int, default=2, help="interleaved rounds")
    parser.add_argument(
        "--svml-python",
        default="/tmp/venv-svml61/bin/python",
        help="an interpreter whose Numba has SVML",
    )
    parser.add_argument("--json", help="write the figures to this file")
    args = parser.parse_args(argv)

    import numpy as np

    import prescribed as ps
    from prescribed.scenario import load_scenario, packaged_scenario
    from prescribed.sim.backends.lanes import run_lanes
    from prescribed.sim.metrics import METRIC_NAMES
    from prescribed.sim.simulate import pack

    sc = load_scenario(packaged_scenario("paper-ts6-accel"))
    rng = np.random.default_rng(1)
    x0 = np.column_stack(
        [
            rng.uniform([-1, -1.2, -1], [1, 1.2, 1], (args.runs, 3)),
            rng.uniform(-2, 2, (args.runs, 3)),
        ]
    )
    lanes_method = ps.FixedStep(dt=1e-3, record_every=0, backend="lanes")
    sc.simulate(initial=x0[:8], method=lanes_method)  # build or load the library
    packed = pack(
        sc.plant,
        sc.controller,
        sc.reference,
        sc.disturbance,
        x0,
        ps.MetricSpec(deadline=sc.deadline),
    )
    floor_method = ps.FixedStep(dt=1e-3, record_every=0)
    run_lanes(packed, 10, floor_method, floor=True)
    svml_python = Path(args.svml_python)
    svml_lib = str(svml_python.parent.parent / "lib")
    contenders = {"numba SoA (this Numba, no SVML)": (sys.executable, {})}
    if svml_python.exists():
        contenders["numba SoA (SVML env, SVML off)"] = (
            str(svml_python),
            {"LD_LIBRARY_PATH": svml_lib, "NUMBA_DISABLE_INTEL_SVML": "1"},
        )
        contenders["numba SoA (SVML env, SVML on)"] = (
            str(svml_python),
            {"LD_LIBRARY_PATH": svml_lib},
        )
    else:
        print(f"no {svml_python}: the SVML rows are left out")
    gcc = os.environ.get("CC") or shutil.which("gcc")
    best: dict = {}
    cpu: dict = {}
    info: dict = {}
    with tempfile.TemporaryDirectory(prefix="prescribed-soa-") as tmp:
        folder = Path(tmp)
        np.save(folder / "x0.npy", x0)
        (folder / "x0.bin").write_bytes(np.ascontiguousarray(x0, dtype="<f8").tobytes())
        vector = None
        if gcc:
            vector = folder / "vector"
            floor_c = Path(__file__).resolve().parent / "floor" / "vector.c"
            subprocess.run(
                [
                    gcc,
                    "-std=gnu11",
                    "-O3",
                    "-march=native",
                    "-mprefer-vector-width=512",
                    "-ffast-math",
                    "-fno-builtin-sin",
                    "-fno-builtin-cos",
                    "-fopenmp",
                    str(floor_c),
                    "-o",
                    str(vector),
                    "-lmvec",
                    "-lm",
                ],
                check=True,
            )
        workers = {
            label: _Worker(python, env, str(folder / "x0.npy"), str(folder / f"{k}.npy"))
            for k, (label, (python, env)) in enumerate(contenders.items())
        }
        for w in workers.values():  # they compile side by side
            w.ready()

        def keep(label, seconds, cpu_s):
            best[label] = min(best.get(label, math.inf), seconds)
            cpu[label] = min(cpu.get(label, math.inf), cpu_s)

        def timed(label, fn):
            c0, t0 = time.process_time(), time.perf_counter()
            out = fn()
            keep(label, time.perf_counter() - t0, time.process_time() - c0)
            return out

        for _ in range(args.repeat):  # interleaved: a change of load hits every contender
            for label, w in workers.items():
                keep(label, *w.time())
            lanes = timed("lanes", lambda: sc.simulate(initial=x0, method=lanes_method))
            timed("lanes' SIMD C floor", lambda: run_lanes(packed, STEPS, floor_method, floor=True))
            if vector is not None:
                before = resource.getrusage(resource.RUSAGE_CHILDREN)
                done = subprocess.run(
                    [str(vector), str(args.runs), "--initial", str(folder / "x0.bin")],
                    capture_output=True,
                    text=True,
                    check=True,
                )
                after = resource.getrusage(resource.RUSAGE_CHILDREN)
                keep(
                    "vector C floor",
                    float(re.search(r"seconds (\S+)", done.stdout).group(1)),
                    after.ru_utime + after.ru_stime - before.ru_utime - before.ru_stime,
                )
        for label, w in workers.items():
            info[label] = {**w.finish(), "rows": np.load(w.out_file)}
    work = args.runs * STEPS
    print(
        f"{args.runs} runs × {STEPS} steps, {os.cpu_count()} cores, load average "
        f"{os.getloadavg()[0]:.2f}; best of {args.repeat} interleaved rounds"
    )
    print(
        f"{'':36s} {'wall s':>7s} {'M drone-steps/s':>16s} {'lanes / this':>13s} "
        f"{'CPU s':>7s} {'lanes / this (CPU)':>19s}"
    )
    for label, seconds in best.items():
        print(
            f"{label:36s} {seconds:7.2f} {work / seconds / 1e6:16.2f} "
            f"{best['lanes'] / seconds:13.2f} {cpu[label]:7.2f} "
            f"{cpu['lanes'] / cpu[label]:19.2f}"
        )
    figures = {"runs": args.runs, "seconds": best, "cpu_seconds": cpu}
    for label, got in info.items():
        rows = got.pop("rows")
        same = bool(np.array_equal(rows[:, 0].astype(int), lanes.status))
        done = lanes.status == 0
        ref = lanes.metrics[done, METRIC_NAMES.index("error_at_ts")]
        diff = float(np.max(np.abs(rows[done, 1] - ref) / np.abs(ref), initial=0.0))
        got.update({"statuses_equal_lanes": same, "error_at_ts_max_relative_difference": diff})
        figures[label] = got
        print(
            f"{label}: Numba {got['numba']}, SVML {got['svml']}, svml calls "
            f"{got['svml_calls'] or 'none'}, {got['ymm_operands']} ymm operands in the "
            f"lane loops; paper figures reproduced {got['paper_figures_reproduced']}"
            f"; statuses equal the lanes' {same}; error_at_ts within {diff:.1e} of the lanes'"
        )
    if args.json:
        Path(args.json).write_text(json.dumps(figures, indent=2))
    return figures


if __name__ == "__main__":
    if len(sys.argv) > 1 and sys.argv[1] == "--worker":
        worker(sys.argv[2], sys.argv[3])
    else:
        main()
