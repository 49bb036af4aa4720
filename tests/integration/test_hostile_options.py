"""Hostile command-line options: bad --dask addresses and bad --out folders exit 2, one line."""

import subprocess
import sys
from pathlib import Path

import pytest

from prescribed.cli import dask_address_ok
from tests.requirements import require_extra

SCENARIOS = Path(__file__).resolve().parents[2] / "src" / "prescribed" / "scenarios"
CLI = [sys.executable, "-m", "prescribed.cli"]


def _error_line(proc):
    assert proc.returncode == 2, (proc.returncode, proc.stderr)
    lines = proc.stderr.splitlines()
    assert len(lines) == 1 and lines[0].startswith("prescribed: error: "), proc.stderr
    return lines[0]


def _small_sweep(tmp_path):
    base = (SCENARIOS / "paper-ts6-accel.toml").read_text()
    (tmp_path / "base.toml").write_text(
        base.replace("duration = 30.0", "duration = 2.0").replace("ts = 6.0", "ts = 1.5")
    )
    path = tmp_path / "sweep.toml"
    path.write_text(
        'runs = 4\nchunk = 2\nscenario = "base.toml"\n'
        '[vary]\n"initial.attitude" = { uniform = [[-1, -1, -1], [1, 1, 1]] }\n'
    )
    return path


@pytest.mark.parametrize(
    "address",
    [
        "",
        "foo://127.0.0.1:8786",
        "tcp://127.0.0.1:notaport",
        "tcp://127.0.0.1",
        "tcp://scheduler:99999",
        "127.0.0.1:8786",
        "tcp://:8786",
        "LOCAL",
    ],
)
def test_bad_dask_addresses_are_refused_before_anything_runs(tmp_path, address):
    out = tmp_path / "o"
    proc = subprocess.run(
        [*CLI, "sweep", str(_small_sweep(tmp_path)), "--out", str(out), "--dask", address],
        capture_output=True,
        text=True,
        timeout=120,
    )
    line = _error_line(proc)
    assert line.startswith("prescribed: error: --dask: ") and repr(address) in line, line
    assert not out.exists()


def test_good_dask_addresses_pass_the_check():
    for address in (
        "local",
        "tcp://127.0.0.1:8786",
        "tls://scheduler.example.org:8786",
        "ucx://[::1]:8786",
        "inproc://10.0.0.1/1234/1",
    ):
        assert dask_address_ok(address), address


def test_an_unreachable_scheduler_is_one_line_naming_dask(tmp_path):
    require_extra("dask", "dask", "distributed")
    proc = subprocess.run(
        [
            *CLI,
            "sweep",
            str(_small_sweep(tmp_path)),
            "--out",
            str(tmp_path / "o"),
            "--dask",
            "tcp://127.0.0.1:1",
        ],
        capture_output=True,
        text=True,
        timeout=120,
    )
    line = _error_line(proc)
    assert line.startswith("prescribed: error: --dask tcp://127.0.0.1:1: cannot connect"), line
