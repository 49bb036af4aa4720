"""A damaged sweep folder on --resume: damaged chunks are computed again, a damaged manifest
is refused with one line naming it."""

import json
import shutil
import subprocess
import sys
from pathlib import Path

import pandas as pd
import pytest

from prescribed.cli import main

SCENARIOS = Path(__file__).resolve().parents[2] / "src" / "prescribed" / "scenarios"
POSITIVE = "a positive integer"


@pytest.fixture(scope="module")
def finished(tmp_path_factory):
    """A complete sweep folder (12 runs in 3 chunks) and its rows."""
    root = tmp_path_factory.mktemp("resume")
    base = (SCENARIOS / "paper-ts6-accel.toml").read_text()
    (root / "base.toml").write_text(
        base.replace("duration = 30.0", "duration = 2.0").replace("ts = 6.0", "ts = 1.5")
    )
    sweep = root / "sweep.toml"
    sweep.write_text(
        'runs = 6\nseed = 3\nchunk = 4\nscenario = "base.toml"\n[vary]\n'
        '"initial.attitude" = { uniform = [[-1, -1, -1], [1, 1, 1]] }\n[grid]\n'
        '"disturbance.enters" = ["torque", "acceleration"]\n'
    )
    out = root / "done"
    assert main(["sweep", str(sweep), "--out", str(out)]) == 0
    return sweep, out, pd.read_parquet(out / "runs.parquet")


def _copy(finished, tmp_path):
    sweep, out, rows = finished
    copy = tmp_path / "copy"
    shutil.copytree(out, copy)
    (copy / "runs.parquet").unlink()
    return sweep, copy, rows, sorted((copy / "chunks").glob("chunk-*.parquet"))


def test_a_truncated_chunk_is_removed_and_computed_again(finished, tmp_path):
    sweep, out, rows, chunks = _copy(finished, tmp_path)
    assert len(chunks) == 3
    data = chunks[1].read_bytes()
    chunks[1].write_bytes(data[: len(data) // 2])
    chunks[2].write_bytes(b"")
    proc = subprocess.run(
        [
            sys.executable,
            "-m",
            "prescribed.cli",
            "sweep",
            str(sweep),
            "--out",
            str(out),
            "--resume",
        ],
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert proc.returncode == 0, proc.stderr
    warnings = [line for line in proc.stderr.splitlines() if "warning" in line]
    assert len(warnings) == 2 and "Traceback" not in proc.stderr, proc.stderr
    for chunk, line in zip(chunks[1:], warnings, strict=True):
        assert line.startswith(f"prescribed: warning: {chunk} was damaged (cannot be read")
        assert line.endswith("removed, its runs are computed again")
    pd.testing.assert_frame_equal(pd.read_parquet(out / "runs.parquet"), rows)
    assert chunks[1].read_bytes() == data


def test_a_chunk_holding_other_rows_is_computed_again(finished, tmp_path, capsys):
    sweep, out, rows, chunks = _copy(finished, tmp_path)
    shutil.copy(chunks[0], chunks[1])  # 4 rows, but runs 0-3 instead of 4-7
    shutil.copy(chunks[0], chunks[2])  # runs 8-11 expected, and only 4 rows of 4: same count
    small = pd.read_parquet(chunks[0]).iloc[:2]
    small.to_parquet(chunks[0], index=False)  # 2 rows instead of 4
    assert main(["sweep", str(sweep), "--out", str(out), "--resume"]) == 0
    err = capsys.readouterr().err.splitlines()
    assert f"prescribed: warning: {chunks[0]} was damaged (2 rows instead of 4)" in err[0]
    assert f"{chunks[1]} was damaged (its rows are not runs 4 to 7)" in err[1]
    assert f"{chunks[2]} was damaged (its rows are not runs 8 to 11)" in err[2]
    pd.testing.assert_frame_equal(pd.read_parquet(out / "runs.parquet"), rows)


@pytest.mark.parametrize(
    ("manifest", "what"),
    [
        (b"", "empty file"),
        (b"   \n", "empty file"),
        (b'{"fingerprint": "abc", "runs"', "not JSON"),
        (b"\xff\xfe", "not UTF-8 text"),
        (b"[1, 2, 3]", "not a JSON object but list"),
        (b'{"runs": 12, "chunk": 4}', "fingerprint must be a string, got nothing"),
        (b'{"fingerprint": 5, "runs": 12, "chunk": 4}', "fingerprint must be a string, got 5"),
        (b'{"fingerprint": "f", "runs": "12", "chunk": 4}', f"runs must be {POSITIVE}, got '12'"),
        (b'{"fingerprint": "f", "runs": 12, "chunk": true}', f"chunk must be {POSITIVE}, got True"),
        (b'{"fingerprint": "f", "runs": 12, "chunk": -4}', f"chunk must be {POSITIVE}, got -4"),
        (b'{"fingerprint": "f", "runs": 12, "chunk": 4.0}', f"chunk must be {POSITIVE}, got 4.0"),
    ],
)
def test_a_damaged_manifest_is_one_line_saying_what_to_do(
    finished, tmp_path, capsys, manifest, what
):
    sweep, out, _, chunks = _copy(finished, tmp_path)
    (out / "sweep.json").write_bytes(manifest)
    for extra in (["--resume"], []):
        assert main(["sweep", str(sweep), "--out", str(out), *extra]) == 2
        err = capsys.readouterr().err.splitlines()
        assert len(err) == 1, err
        assert err[0].startswith(f"prescribed: error: {out / 'sweep.json'} is damaged ({what}")
        assert err[0].endswith(
            f"; it identifies the sweep, so the chunks in {out} cannot be "
            f"checked: remove {out} or choose another --out, and run the "
            "sweep again"
        ), err
    assert sorted((out / "chunks").glob("*.parquet")) == chunks  # nothing was touched
    assert not (out / "runs.parquet").exists()


def test_an_intact_manifest_of_another_sweep_is_still_refused(finished, tmp_path, capsys):
    sweep, out, _, _ = _copy(finished, tmp_path)
    manifest = json.loads((out / "sweep.json").read_text())
    manifest["fingerprint"] = "0" * 16
    (out / "sweep.json").write_text(json.dumps(manifest))
    assert main(["sweep", str(sweep), "--out", str(out), "--resume"]) == 2
    assert "holds a different sweep" in capsys.readouterr().err
