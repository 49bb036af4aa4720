"""The scripts in examples/ run as a user would run them, and print what they promise."""

import json
import subprocess
import sys
from pathlib import Path

import pytest

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"


@pytest.mark.parametrize(
    ("script", "expected"),
    [
        ("custom_law.py", ["PD ", "PaperPPT", "max|z1| at 6 s"]),
        ("custom_reference.py", ["waypoints: SimResult(1 run", "figure eight: max|z1| at ts"]),
    ],
)
def test_example_runs(script, expected):
    done = subprocess.run(
        [sys.executable, str(EXAMPLES / script)],
        capture_output=True,
        text=True,
        timeout=600,
        cwd=EXAMPLES.parent,
    )
    assert done.returncode == 0, done.stderr
    for text in expected:
        assert text in done.stdout


def test_the_flight_study_writes_its_page_from_its_flights(tmp_path):
    """The study's page quotes the medians its JSON holds (two flights of one law)."""
    out = tmp_path / "study"
    done = subprocess.run(
        [
            sys.executable,
            str(EXAMPLES / "flight_study.py"),
            "--runs",
            "2",
            "--laws",
            "se3-attitude",
            "--out",
            str(out),
        ],
        capture_output=True,
        text=True,
        timeout=600,
        cwd=EXAMPLES.parent,
    )
    assert done.returncode == 0, done.stderr
    summary = json.loads((out / "study.json").read_text())["laws"]["se3-attitude"]
    page = (out / "study.md").read_text()
    assert summary["ok"] == 2 and "| `se3-attitude` | 2/2 (ok 2) |" in page
    assert f"median position RMSE {summary['position_rmse']['median']:.3g} m" in page
    assert (out / "figures" / "position_rmse.png").stat().st_size > 0
    assert (out / "figures" / "paths.png").stat().st_size > 0
