"""An interrupted `prescribed run` leaves the old file or the new one, never a partial file."""

import json
import signal
import subprocess
import sys
import time
from pathlib import Path

import pandas as pd

SCENARIO = Path(__file__).resolve().parents[2] / "src" / "prescribed" / "scenarios"
OLD = "old content\n"


def _check(out: Path):
    text = (out / "trajectory.csv").read_text()
    if text != OLD:
        table = pd.read_csv(out / "trajectory.csv")
        assert len(table) == 30001 and table.notna().all().all()
    meta = (out / "metrics.json").read_text()
    if meta != OLD:
        assert json.loads(meta)["status"] == "ok"
    return text != OLD


def test_killed_run_leaves_old_or_complete_files(tmp_path):
    for i, delay in enumerate([0.4, 0.8, 1.2, 1.6, 2.4]):
        out = tmp_path / f"o{i}"
        out.mkdir()
        for name in ("trajectory.csv", "metrics.json"):
            (out / name).write_text(OLD)
        proc = subprocess.Popen(
            [
                sys.executable,
                "-m",
                "prescribed.cli",
                "run",
                str(SCENARIO / "paper-ts6-accel.toml"),
                "--out",
                str(out),
            ],
            stdout=subprocess.DEVNULL,
            stderr=subprocess.DEVNULL,
        )
        time.sleep(delay)
        proc.send_signal(signal.SIGKILL)
        proc.wait()
        _check(out)
    final = tmp_path / "complete"
    subprocess.run(
        [
            sys.executable,
            "-m",
            "prescribed.cli",
            "run",
            str(SCENARIO / "paper-ts6-accel.toml"),
            "--out",
            str(final),
        ],
        check=True,
    )
    assert _check(final)
    assert not list(final.glob(".*.tmp"))


def test_killed_reproduce_leaves_no_partial_figure_or_summary(tmp_path):
    out = tmp_path / "paper"
    out.mkdir()
    (out / "summary.json").write_text(OLD)
    proc = subprocess.Popen(
        [
            sys.executable,
            "-m",
            "prescribed.cli",
            "reproduce",
            "--out",
            str(out),
            "--no-adaptive",
            "--no-tradeoff",
        ],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
    )
    time.sleep(4.0)
    proc.send_signal(signal.SIGKILL)
    proc.wait()
    summary = (out / "summary.json").read_text()
    assert summary == OLD or "main" in json.loads(summary)
    for png in out.rglob("*.png"):
        data = png.read_bytes()
        assert data.startswith(b"\x89PNG") and data.endswith(b"IEND\xaeB`\x82"), png
    for pdf in out.rglob("*.pdf"):
        assert pdf.read_bytes().rstrip().endswith(b"%%EOF"), pdf
    for csv in out.rglob("trajectory.csv"):
        assert csv.read_text().endswith("\n")
        table = pd.read_csv(csv)
        assert table.shape[1] == 13 and table.notna().all().all()
        metrics = csv.parent / "metrics.json"  # written after the CSV: may not exist yet
        if metrics.exists():
            assert table["t"].iloc[-1] == json.loads(metrics.read_text())["end_time"]


def test_atomic_files_get_the_ordinary_permissions(tmp_path):
    import os

    from prescribed.output.files import atomic_write_text

    atomic_write_text(tmp_path / "a.txt", "x")
    (tmp_path / "b.txt").write_text("x")
    assert os.stat(tmp_path / "a.txt").st_mode == os.stat(tmp_path / "b.txt").st_mode
