"""Bad input gives one line of plain text naming the offending field, and exit code 2."""

import subprocess
import sys
from pathlib import Path

import pytest

from prescribed._messages import numba_reason

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"
CLI = [sys.executable, "-m", "prescribed.cli"]

UNCOMPILABLE = '''
from dataclasses import dataclass

import prescribed as ps


@ps.law
@dataclass(frozen=True)
class AddsText:
    kp: float = 2.0

    @staticmethod
    def torque(t, x, ref, p, memory, tau):
        for i in range(3):
            tau[i] = -p.kp * x[i] + "a"


@ps.law
@dataclass(frozen=True)
class ReadsNoField:
    kp: float = 2.0

    @staticmethod
    def torque(t, x, ref, p, memory, tau):
        tau[0] = p.gain
'''


def _scenario(folder: Path, kind: str) -> Path:
    text = (EXAMPLES / "pd.toml").read_text(encoding="utf-8")
    text = text.replace('kind = "my_laws:PD"', f'kind = "{kind}"').replace("kd = 0.3\n", "")
    path = folder / f"{kind.split(':')[-1]}.toml"
    path.write_text(text.replace("kp = 2.0\n", ""), encoding="utf-8")
    return path


def error_line(proc) -> str:
    """The one line a refused command prints, checked to be plain text with exit code 2."""
    lines = proc.stderr.splitlines()
    assert proc.returncode == 2, proc.stderr
    assert len(lines) == 1 and lines[0].startswith("prescribed: error: "), proc.stderr
    assert "\x1b" not in proc.stderr and "Traceback" not in proc.stderr
    return lines[0]


@pytest.mark.parametrize(("law", "reason"), [
    ("AddsText", "add(float64, Literal[str](a))"),
    ("ReadsNoField", "no field 'gain'"),
])  # fmt: skip
def test_a_law_numba_cannot_compile_gives_its_reason_in_one_plain_line(tmp_path, law, reason):
    (tmp_path / "uncompilable.py").write_text(UNCOMPILABLE, encoding="utf-8")
    path = _scenario(tmp_path, f"uncompilable:{law}")
    proc = subprocess.run([*CLI, "validate", str(path)], capture_output=True, text=True,
                          timeout=300)  # fmt: skip
    line = error_line(proc)
    assert "controller.kind" in line and f"{law}.torque" in line and reason in line, line
    assert "Failed in nopython mode" not in line


def test_numba_reason_strips_the_colours_and_the_banner():
    report = ("Failed in nopython mode pipeline (step: nopython frontend)\n\x1b[1m\x1b[1mFailed in "
              "nopython mode pipeline (step: nopython frontend)\n\x1b[1m\x1b[1mNameError: name "
              "'k' is not defined\x1b[0m\n\x1b[0m\x1b[1mDuring: Pass nopython_type_inference"
              "\x1b[0m")
    assert numba_reason(report) == "NameError: name 'k' is not defined"
