"""Two writers into one output folder: the second is refused, the rows are never mixed."""

import os
import re
import subprocess
import sys
from pathlib import Path

import pandas as pd

from prescribed.output.files import LOCK_NAME, FolderLock
from prescribed.study.sweep import load_sweep
from prescribed.study.sweep_exec import run_sweep

SCENARIOS = Path(__file__).resolve().parents[2] / "src" / "prescribed" / "scenarios"
CLI = [sys.executable, "-m", "prescribed.cli"]


def _sweep_files(tmp_path):
    base = (SCENARIOS / "paper-ts6-accel.toml").read_text()
    (tmp_path / "base.toml").write_text(base.replace("duration = 30.0", "duration = 10.0"))
    paths = []
    for seed in (1, 2):  # two different sweeps, so mixed rows would show
        path = tmp_path / f"s{seed}.toml"
        path.write_text(f"""
runs = 200
seed = {seed}
chunk = 25
scenario = "base.toml"
[vary]
"initial.attitude" = {{ uniform = [[-1.0, -1.2, -1.0], [1.0, 1.2, 1.0]] }}
[grid]
"disturbance.enters" = ["torque", "acceleration"]
""")
        paths.append(path)
    return paths


def _busy_line(out, pid):
    return (
        f"prescribed: error: --out {out}: {out} is in use by another prescribed process "
        f"(pid {pid}); wait for it to finish or choose another --out"
    )


def test_two_concurrent_sweeps_into_one_folder_one_is_refused(tmp_path):
    paths = _sweep_files(tmp_path)
    references = [
        run_sweep(load_sweep(p), tmp_path / f"ref{i}", progress=False) for i, p in enumerate(paths)
    ]
    for attempt in range(3):
        out = tmp_path / f"o{attempt}"
        order = paths if attempt % 2 == 0 else paths[::-1]
        procs = [
            subprocess.Popen(
                [*CLI, "sweep", str(p), "--out", str(out)],
                stdout=subprocess.PIPE,
                stderr=subprocess.PIPE,
                text=True,
            )
            for p in order
        ]
        results = [
            (p, *proc.communicate(timeout=300), proc.returncode)
            for p, proc in zip(order, procs, strict=True)
        ]
        codes = sorted(rc for *_, rc in results)
        assert codes == [0, 2], results
        (winner, *_), (_, _, err, _) = sorted(results, key=lambda r: r[-1])
        winner_pid = procs[order.index(winner)].pid
        assert err.splitlines() == [_busy_line(out, winner_pid)], err
        table = pd.read_parquet(out / "runs.parquet")
        assert len(table) == 400 and list(table["run"]) == list(range(400))
        pd.testing.assert_frame_equal(table, references[paths.index(winner)])
        assert len(list((out / "chunks").glob("*.parquet"))) == 16


def test_run_and_compare_refuse_a_locked_folder_naming_the_holder(tmp_path):
    out = tmp_path / "busy"
    scenario = str(SCENARIOS / "paper-ts6-accel.toml")
    with FolderLock(out):
        assert (out / LOCK_NAME).read_text().strip() == str(os.getpid())
        for args in (
            ["run", scenario],
            ["compare", scenario, "--controllers", "smc"],
            ["reproduce", "--no-adaptive", "--no-tradeoff"],
        ):
            proc = subprocess.run(
                [*CLI, *args, "--out", str(out)], capture_output=True, text=True, timeout=300
            )
            assert proc.returncode == 2, proc.stderr
            assert proc.stderr.splitlines() == [_busy_line(out, os.getpid())]
        assert sorted(p.name for p in out.iterdir()) == [LOCK_NAME]  # nothing was written


def test_the_lock_is_released_when_the_holder_dies(tmp_path):
    out = tmp_path / "o"
    holder = subprocess.Popen(
        [
            sys.executable,
            "-c",
            "import sys, time; "
            "from prescribed.output.files import FolderLock; "
            f"lock = FolderLock({str(out)!r}); print('locked', flush=True); "
            "time.sleep(600)",
        ],
        stdout=subprocess.PIPE,
        text=True,
    )
    try:
        assert holder.stdout.readline().strip() == "locked"
        try:
            FolderLock(out)
        except OSError as exc:
            assert re.search(rf"\(pid {holder.pid}\)", str(exc)), exc
        else:
            raise AssertionError("a second lock on a held folder was granted")
    finally:
        holder.kill()
        holder.wait()
    with FolderLock(out) as lock:  # the OS dropped the dead holder's lock
        assert lock.folder == out
