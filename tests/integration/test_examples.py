"""The scripts in examples/ run as a user would run them, and print what they promise."""

import subprocess
import sys
from pathlib import Path

import pytest

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"


@pytest.mark.parametrize(("script", "expected"), [
    ("custom_law.py", ["PD ", "PaperPPT", "max|z1| at 6 s"]),
    ("custom_reference.py", ["waypoints: SimResult(1 run", "figure eight: max|z1| at ts"]),
])  # fmt: skip
def test_example_runs(script, expected):
    done = subprocess.run([sys.executable, str(EXAMPLES / script)], capture_output=True,
                          text=True, timeout=600, cwd=EXAMPLES.parent)  # fmt: skip
    assert done.returncode == 0, done.stderr
    for text in expected:
        assert text in done.stdout
