"""Output folders: an empty or file --out is refused before any work, stale temporaries of a
killed write are removed, and compare clears the subfolders of an earlier compare."""

import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from prescribed.cli import main
from prescribed.output.files import LOCK_NAME

SCENARIOS = Path(__file__).resolve().parents[2] / "src" / "prescribed" / "scenarios"
CLI = [sys.executable, "-m", "prescribed.cli"]


def _short(tmp_path):
    text = (SCENARIOS / "paper-ts6-accel.toml").read_text()
    path = tmp_path / "short.toml"
    path.write_text(
        text.replace("duration = 30.0", "duration = 2.0").replace("ts = 6.0", "ts = 1.5")
    )
    return path


def _sweep(tmp_path):
    _short(tmp_path)
    path = tmp_path / "sweep.toml"
    path.write_text('runs = 2\nscenario = "short.toml"\n')
    return path


def _commands(tmp_path):
    scenario = str(_short(tmp_path))
    return {
        "run": ["run", scenario],
        "compare": ["compare", scenario, "--controllers", "smc"],
        "sweep": ["sweep", str(_sweep(tmp_path))],
        "reproduce": ["reproduce", "--no-adaptive", "--no-tradeoff"],
    }


@pytest.mark.parametrize("command", ["run", "compare", "sweep", "reproduce"])
def test_an_empty_out_is_refused_and_nothing_is_written(tmp_path, command):
    args = _commands(tmp_path)[command]
    work = tmp_path / "cwd"
    work.mkdir()
    proc = subprocess.run(
        [*CLI, *args, "--out", ""], capture_output=True, text=True, cwd=work, timeout=120
    )
    assert proc.returncode == 2
    assert proc.stderr.splitlines() == [
        "prescribed: error: --out: must name a folder, got an empty string"
    ]
    assert list(work.iterdir()) == []


@pytest.mark.parametrize("command", ["run", "compare", "sweep", "reproduce"])
def test_an_out_that_is_a_file_is_refused_before_simulating(tmp_path, capsys, command):
    args = _commands(tmp_path)[command]
    target = tmp_path / "existing.txt"
    target.write_text("keep me\n")
    assert main([*args, "--out", str(target)]) == 2
    captured = capsys.readouterr()
    assert captured.err.splitlines() == [
        f"prescribed: error: --out {target}: is a file, not a folder; choose another --out"
    ]
    assert captured.out == ""  # no status line: nothing was simulated
    assert target.read_text() == "keep me\n"


def test_stale_temporaries_are_removed_by_the_next_write(tmp_path, capsys):
    out = tmp_path / "o"
    (out / "sub").mkdir(parents=True)
    stale = [
        out / ".trajectory.csv.k3j_9x0a.tmp",
        out / ".result.npz.abcdefgh.tmp",
        out / "sub" / ".metrics.json.0123456z.tmp",
    ]
    kept = [out / ".notes.tmp", out / "draft.tmp", out / ".x.ABCDEFGH.tmp", out / "notes.txt"]
    for path in stale + kept:
        path.write_bytes(b"x" * 1000)
    assert main(["run", str(_short(tmp_path)), "--out", str(out)]) == 0
    assert not any(p.exists() for p in stale)
    assert all(p.exists() for p in kept)
    assert set(out.rglob("*.tmp")) == {p for p in kept if p.suffix == ".tmp"}


def test_a_killed_run_leaves_no_temporaries_after_the_next_run(tmp_path):
    out = tmp_path / "o"
    scenario = str(SCENARIOS / "paper-ts6-accel.toml")
    left = []
    for _ in range(5):  # kill while a temporary is being written, until one is left behind
        proc = subprocess.Popen(
            [*CLI, "run", scenario, "--out", str(out)],
            stdout=subprocess.DEVNULL,
            stderr=subprocess.DEVNULL,
        )
        while proc.poll() is None and not list(out.glob(".*.tmp")):
            time.sleep(0.001)
        proc.send_signal(signal.SIGKILL)
        proc.wait()
        left = list(out.glob(".*.tmp"))
        if left:
            break
    assert left, "no kill landed during a write"
    subprocess.run(
        [*CLI, "run", scenario, "--out", str(out)], check=True, timeout=300, capture_output=True
    )
    assert sorted(p.name for p in out.iterdir()) == sorted(
        [LOCK_NAME, "metrics.json", "provenance.json", "result.npz", "trajectory.csv"]
    )


def test_compare_removes_the_subfolders_of_an_earlier_compare(tmp_path, capsys):
    scenario = str(_short(tmp_path))
    out = tmp_path / "cmp"
    assert main(["compare", scenario, "--controllers", "smc,backstepping", "--out", str(out)]) == 0
    (out / "smc-notes").mkdir()  # not a controller folder: kept
    (out / "none").mkdir()
    (out / "none" / "notes.txt").write_text("mine")  # not only a run's files: kept
    capsys.readouterr()
    assert main(["compare", scenario, "--controllers", "smc", "--out", str(out)]) == 0
    assert f"removed 1 folder(s) of an earlier compare from {out}: backstepping" in (
        capsys.readouterr().out
    )
    folders = {p.name for p in out.iterdir() if p.is_dir()}
    assert folders == {"smc", "smc-notes", "none"}
    assert (
        main(
            ["compare", scenario, "--controllers", "smc", "--rates", "500,1000", "--out", str(out)]
        )
        == 0
    )
    assert {p.name for p in out.iterdir() if p.is_dir()} == {
        "smc-500Hz",
        "smc-1000Hz",
        "smc-notes",
        "none",
    }
    assert (
        main(["compare", scenario, "--controllers", "smc", "--rates", "1000", "--out", str(out)])
        == 0
    )
    assert {p.name for p in out.iterdir() if p.is_dir()} == {"smc-1000Hz", "smc-notes", "none"}
