"""A law's faults end its runs with a status and a message, never as a success or a crash.

A law that raises, or writes outside ``tau`` or its memory, ends its run ``law_error``
with one line saying what it did, on ``prescribed run`` and on ``prescribed sweep`` with
either backend; ``--timeout`` ends the runs still going ``timeout``; Ctrl-C stops a law
that never returns.
"""

import json
import os
import signal
import subprocess
import sys
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

import prescribed as ps
from prescribed.sim.faults import time_limit
from prescribed.sim.result import Status
from prescribed.sim.simulate import BackendError

LAWS = """
from dataclasses import dataclass

import prescribed as ps


@ps.law
@dataclass(frozen=True)
class Raises:
    kp: float = 2.0

    @staticmethod
    def torque(t, x, ref, p, memory, tau):
        if t >= 0.05:
            raise ValueError("gain schedule has no entry here")
        for i in range(3):
            tau[i] = -p.kp * (x[i] - ref[i]) - x[3 + i]


@ps.law
@dataclass(frozen=True)
class WritesPastTau:
    kp: float = 2.0

    @staticmethod
    def torque(t, x, ref, p, memory, tau):
        for i in range(3):
            tau[i] = -p.kp * (x[i] - ref[i]) - x[3 + i]
        if t >= 1.0:
            k = 5 if t > 0.0 else 0  # in range or not by the time: no translation refuses it
            tau[k] = 1.0


@ps.law(memory_size=2)
@dataclass(frozen=True)
class WritesPastMemory:
    kp: float = 2.0

    @staticmethod
    def torque(t, x, ref, p, memory, tau):
        for i in range(3):
            tau[i] = -p.kp * (x[i] - ref[i]) - x[3 + i]
        memory[0] += 1.0
        if t >= 0.05:
            k = 2 if t > 0.0 else 1  # in range or not by the time: no translation refuses it
            memory[k] = 1.0


@ps.law(memory_size=2)
@dataclass(frozen=True)
class WritesPastMemoryConstant:
    kp: float = 2.0

    @staticmethod
    def torque(t, x, ref, p, memory, tau):
        for i in range(3):
            tau[i] = -p.kp * (x[i] - ref[i]) - x[3 + i]
        if t >= 0.05:
            memory[2] = 1.0


@ps.law
@dataclass(frozen=True)
class NeverReturns:
    kp: float = 2.0

    @staticmethod
    def torque(t, x, ref, p, memory, tau):
        for i in range(3):
            tau[i] = -p.kp * (x[i] - ref[i]) - x[3 + i]
        if t >= 0.05:
            while tau[0] == tau[0]:
                tau[1] += 1.0


@ps.law(compiled=False)
@dataclass(frozen=True)
class PythonRaises:
    kp: float = 2.0

    @staticmethod
    def torque(t, x, ref, p, memory, tau):
        if t >= 0.05:
            raise KeyError("no such mode")
        for i in range(3):
            tau[i] = -p.kp * (x[i] - ref[i]) - x[3 + i]
"""

SCENARIO = """
duration = {duration}
[plant]
inertia = [0.039, 0.039, 0.071]
[initial]
attitude = [0.3, 0.2, -0.4]
rate = [0.0, 0.0, 0.0]
[reference]
kind = "constant"
value = [0.0, 0.0, 0.0]
[simulation]
method = "rk4"
dt = 0.01
[controller]
kind = "faulty_laws:{law}"
"""

SWEEP = """
runs = 4
seed = 3
chunk = 4
backend = "{backend}"
scenario = "{scenario}"
[vary]
"initial.attitude" = {{ uniform = [[-0.3, -0.3, -0.3], [0.3, 0.3, 0.3]] }}
"""


@pytest.fixture(scope="module")
def laws(tmp_path_factory):
    """The folder of ``faulty_laws.py``, importable."""
    folder = tmp_path_factory.mktemp("faulty")
    (folder / "faulty_laws.py").write_text(LAWS)
    sys.path.insert(0, str(folder))
    import faulty_laws

    yield folder, faulty_laws
    sys.path.remove(str(folder))


def _scenario(folder: Path, law: str, duration: float = 1.2) -> Path:
    path = folder / f"{law}.toml"
    path.write_text(SCENARIO.format(law=law, duration=duration))
    return path


def _cli(*args, cwd=None, timeout=600):
    env = {**os.environ, "PYTHONPATH": os.pathsep.join(sys.path)}
    return subprocess.run(
        [sys.executable, "-m", "prescribed.cli", *map(str, args)],
        capture_output=True,
        text=True,
        cwd=cwd,
        timeout=timeout,
        env=env,
    )


def _simulate(law, backend="numba", runs=2, duration=0.1):
    return ps.simulate(
        plant=ps.Plant(),
        controller=law,
        reference=ps.Constant(np.zeros(3)),
        initial=np.tile([0.3, 0.2, -0.4, 0.0, 0.0, 0.0], (runs, 1)),
        duration=duration,
        method=ps.FixedStep(dt=0.01, backend=backend, record_every=0 if backend == "lanes" else 1),
    )


def test_a_compiled_law_that_raises_ends_law_error_with_its_message(laws, capfd):
    result = _simulate(laws[1].Raises())
    assert result.statuses() == [Status.LAW_ERROR] * 2
    assert "Raises.torque raised ValueError: gain schedule has no entry here" in result.messages[0]
    assert "t = 0.05 s" in result.messages[0]
    assert result.metrics_of(1)["message"] == result.messages[1]
    assert result.rows[0] == 5  # t = 0 … 0.04 s recorded, the failing instant not
    assert "Exception ignored" not in capfd.readouterr().err


def test_a_python_law_that_raises_ends_law_error_with_its_message(laws):
    result = _simulate(laws[1].PythonRaises())
    assert result.statuses() == [Status.LAW_ERROR] * 2
    assert "PythonRaises.torque raised KeyError: 'no such mode'" in result.messages[1]


@pytest.mark.parametrize("backend", ["numba", "lanes"])
def test_writes_outside_the_memory_end_law_error(laws, backend):
    result = _simulate(laws[1].WritesPastMemory(), backend)
    assert result.statuses() == [Status.LAW_ERROR] * 2
    assert "its memory of 2 floats" in result.messages[0]
    assert "t = 0.05 s" in result.messages[0]


def test_a_constant_index_past_the_memory_is_refused_by_the_lanes_and_caught_by_numba(laws):
    """The translation refuses an index it can prove out of range, so "auto" runs the batch on
    the numba kernel, where the write ends the runs law_error."""
    law = laws[1].WritesPastMemoryConstant()
    with pytest.raises(BackendError, match="index 2 into an axis of length 2"):
        _simulate(law, "lanes")
    result = _simulate(law, "auto")
    assert result.statuses() == [Status.LAW_ERROR] * 2


def test_a_law_that_writes_past_tau_after_1_s_ends_law_error_on_every_path(laws):
    folder, _ = laws
    scenario = _scenario(folder, "WritesPastTau")
    run = _cli("run", scenario, "--out", folder / "run")
    assert run.returncode == 0, run.stderr
    assert "realloc" not in run.stderr
    metrics = json.loads((folder / "run" / "metrics.json").read_text())
    assert metrics["status"] == "law_error"
    # compiled with bounds checks, the law raises before it writes
    assert "IndexError" in metrics["message"] and "tau[0:3]" in metrics["message"]
    assert metrics["message"].endswith("at t = 1 s")
    assert run.stderr.count("tau[0:3]") == 1
    for backend in ("numba", "lanes"):
        sweep = folder / f"sweep-{backend}.toml"
        sweep.write_text(SWEEP.format(backend=backend, scenario=scenario.name))
        done = _cli("sweep", sweep, "--out", folder / backend)
        assert done.returncode == 0, done.stderr
        rows = pd.read_parquet(folder / backend / "runs.parquet")
        assert list(rows["status"]) == ["law_error"] * 4, backend
        what = "IndexError" if backend == "numba" else "wrote outside tau"  # the lanes: guards
        assert rows["message"].str.contains(what).all(), backend
        assert rows["message"].str.endswith("at t = 1 s").all(), backend
        assert done.stderr.count("4 runs ended law_error") == 1, done.stderr


def test_a_time_limit_ends_the_runs_still_going_timeout(laws):
    started = time.monotonic()
    with time_limit(0.5):  # 10⁷ periods a run: far more than 0.5 s
        result = ps.simulate(
            plant=ps.Plant(),
            controller=ps.controller("paper-ppt"),
            reference=ps.Constant(np.zeros(3)),
            initial=np.full((2, 6), 0.1),
            duration=1e5,
            method=ps.FixedStep(dt=0.01, record_every=0, backend="numba"),
        )
    assert result.statuses() == [Status.TIMEOUT] * 2
    assert "wall-clock limit of 0.5 s" in result.messages[0]
    assert time.monotonic() - started < 60


def test_a_law_that_never_returns_is_stopped_by_timeout_and_by_ctrl_c(laws):
    folder, _ = laws
    warm = _cli("run", _scenario(folder, "Raises", duration=0.1), "--out", folder / "warm")
    assert warm.returncode == 0, warm.stderr  # the loop is compiled and cached by now
    scenario = _scenario(folder, "NeverReturns")
    run = _cli("run", scenario, "--out", folder / "never", "--timeout", 3)
    assert run.returncode == 3, run.stderr
    assert "did not return" in run.stderr
    env = {**os.environ, "PYTHONPATH": os.pathsep.join(sys.path)}
    errors = folder / "never-2.stderr"
    with errors.open("w") as stderr:  # a file, not a pipe: the child never blocks writing
        child = subprocess.Popen(
            [
                sys.executable,
                "-m",
                "prescribed.cli",
                "run",
                str(scenario),
                "--out",
                str(folder / "never-2"),
            ],
            stderr=stderr,
            env=env,
        )
    try:
        time.sleep(8.0)  # caches are warm: by now the law spins (or the loop is compiling)
        child.send_signal(signal.SIGINT)
        code = child.wait(timeout=120)  # the grace for a law that never returns, under load
        assert code == 130, errors.read_text()
        assert "interrupted" in errors.read_text()
    finally:
        if child.poll() is None:  # never leave a spinning process behind
            child.kill()
            child.wait()


def test_timeout_must_be_a_positive_number_of_seconds(laws):
    folder, _ = laws
    bad = _cli("run", _scenario(folder, "Raises"), "--out", folder / "bad", "--timeout", -1)
    assert bad.returncode == 2
    assert bad.stderr.strip().splitlines() == [
        "prescribed: error: --timeout: must be a finite number of seconds > 0, got -1"
    ]


def test_a_law_that_raises_in_a_sweep_ends_law_error_or_leaves_the_lanes(laws):
    folder, _ = laws
    scenario = _scenario(folder, "Raises", duration=0.5)
    (folder / "raises-auto.toml").write_text(SWEEP.format(backend="auto", scenario=scenario.name))
    done = _cli("sweep", folder / "raises-auto.toml", "--out", folder / "raises-auto")
    assert done.returncode == 0, done.stderr
    rows = pd.read_parquet(folder / "raises-auto" / "runs.parquet")
    assert list(rows["status"]) == ["law_error"] * 4
    assert rows["message"].str.contains("raised ValueError: gain schedule").all()
    assert "Exception ignored" not in done.stderr
    (folder / "raises-lanes.toml").write_text(SWEEP.format(backend="lanes", scenario=scenario.name))
    lanes = _cli("sweep", folder / "raises-lanes.toml", "--out", folder / "raises-lanes")
    assert lanes.returncode == 2
    assert len(lanes.stderr.strip().splitlines()) == 1
    assert "backend: the lane backend cannot run this batch" in lanes.stderr


def test_a_sweep_past_its_time_limit_stops_and_keeps_its_chunks_for_resume(laws):
    folder, _ = laws
    scenario = folder / "long.toml"
    scenario.write_text(
        SCENARIO.format(law="x", duration=1e5).replace(
            'kind = "faulty_laws:x"', 'kind = "paper-ppt"'
        )
    )  # 10⁷ periods a run
    sweep = folder / "long-sweep.toml"
    sweep.write_text(
        SWEEP.format(backend="numba", scenario=scenario.name).replace("chunk = 4", "chunk = 2")
    )
    started = time.monotonic()
    done = _cli("sweep", sweep, "--out", folder / "long", "--timeout", 2)
    assert done.returncode == 3, done.stderr
    assert "wall-clock limit of 2 s" in done.stderr and "--resume" in done.stderr
    assert not (folder / "long" / "runs.parquet").exists()
    assert time.monotonic() - started < 120


@pytest.mark.parametrize(
    ("past", "said"),
    [
        ("tau", "wrote tau[4], outside tau[0:3]"),
        ("memory", "wrote memory[1], outside its memory of 1 floats"),
    ],
)
def test_the_loop_guards_tau_and_the_memory_of_a_law_compiled_without_bounds_checks(past, said):
    @ps.law(memory_size=1)
    @dataclass(frozen=True)
    class Unchecked:
        into_memory: bool = False

        @staticmethod
        def torque(t, x, ref, p, memory, tau):
            for i in range(3):
                tau[i] = 0.0
            if t >= 0.05:  # past the array, into the loop's guard values
                if p.into_memory:
                    memory[1] = 1.0
                else:
                    tau[4] = 1.0

    Unchecked.__module__ = "prescribed.unchecked"  # compiled as the package's laws are
    result = _simulate(Unchecked(into_memory=past == "memory"))
    assert result.statuses() == [Status.LAW_ERROR] * 2
    assert result.messages[0].startswith(f"Unchecked.torque {said}")
    assert result.messages[0].endswith("at t = 0.05 s")
