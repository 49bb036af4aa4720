"""Bad input gives one line of plain text naming the offending field, and exit code 2."""

import subprocess
import sys
from pathlib import Path

import pytest

from prescribed._messages import numba_reason

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"
CLI = [sys.executable, "-m", "prescribed.cli"]

UNCOMPILABLE = """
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
"""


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


@pytest.mark.parametrize(
    ("law", "reason"),
    [
        ("AddsText", "add(float64, Literal[str](a))"),
        ("ReadsNoField", "no field 'gain'"),
    ],
)
def test_a_law_numba_cannot_compile_gives_its_reason_in_one_plain_line(tmp_path, law, reason):
    (tmp_path / "uncompilable.py").write_text(UNCOMPILABLE, encoding="utf-8")
    path = _scenario(tmp_path, f"uncompilable:{law}")
    proc = subprocess.run(
        [*CLI, "validate", str(path)], capture_output=True, text=True, timeout=300
    )
    line = error_line(proc)
    assert "controller.kind" in line and f"{law}.torque" in line and reason in line, line
    assert "Failed in nopython mode" not in line


def test_numba_reason_strips_the_colours_and_the_banner():
    report = (
        "Failed in nopython mode pipeline (step: nopython frontend)\n\x1b[1m\x1b[1mFailed in "
        "nopython mode pipeline (step: nopython frontend)\n\x1b[1m\x1b[1mNameError: name "
        "'k' is not defined\x1b[0m\n\x1b[0m\x1b[1mDuring: Pass nopython_type_inference"
        "\x1b[0m"
    )
    assert numba_reason(report) == "NameError: name 'k' is not defined"


def _validate(path: Path):
    return subprocess.run(
        [*CLI, "validate", str(path)], capture_output=True, text=True, timeout=300
    )


def test_a_kind_whose_module_exits_while_importing_is_refused_with_exit_2(tmp_path):
    (tmp_path / "quitter.py").write_text("raise SystemExit(3)\n", encoding="utf-8")
    line = error_line(_validate(_scenario(tmp_path, "quitter:Law")))
    assert "controller.kind" in line and "SystemExit" in line and "quitter" in line, line


WAYPOINTS = (EXAMPLES / "waypoints.toml").read_text(encoding="utf-8")


def _waypoints(folder: Path, reference: str) -> Path:
    path = folder / "w.toml"
    path.write_text(WAYPOINTS.replace('file = "waypoints.csv"', reference), encoding="utf-8")
    return path


def test_a_waypoint_too_large_for_the_spline_is_refused_naming_it(tmp_path):
    inline = "times = [0.0, 2.0]\nattitudes = [[0.0, 0.0, 0.0], [1e308, 0.1, 0.0]]\n#"
    proc = _validate(_waypoints(tmp_path, inline))
    line = error_line(proc)
    assert "reference.attitudes" in line and "RuntimeWarning" not in proc.stderr, line
    (tmp_path / "huge.csv").write_text("t,phi,theta,psi\n0,0,0,0\n2,1e308,0.1,0\n")
    line = error_line(_validate(_waypoints(tmp_path, 'file = "huge.csv"')))
    assert "reference.file" in line and "huge.csv" in line and "attitudes" in line, line
    crowded = "times = [0.0, 1e-310]\nattitudes = [[0.0, 0.0, 0.0], [1.0, 0.1, 0.0]]\n#"
    assert "reference.times" in error_line(_validate(_waypoints(tmp_path, crowded)))


def test_a_waypoints_file_with_an_overlong_field_is_refused_in_one_line(tmp_path):
    (tmp_path / "long.csv").write_text("t,phi,theta,psi\n0,0,0,0\n2," + "1" * 140_000 + ",0,0\n")
    line = error_line(_validate(_waypoints(tmp_path, 'file = "long.csv"')))
    assert "reference.file" in line and "long.csv" in line and "line 3" in line, line
    assert len(line) < 400


def test_compare_without_a_scenario_ts_says_where_it_reads_the_error(tmp_path, capsys):
    from prescribed.cli import main

    text = (EXAMPLES.parent / "src" / "prescribed" / "scenarios" / "paper-ts6.toml").read_text()
    text = text.replace("duration = 30.0", "duration = 6.5").replace("dt = 0.001", "dt = 0.005")
    body = text.split("[controller]")
    path = tmp_path / "smc.toml"
    path.write_text(
        body[0] + '[controller]\nkind = "smc"\n\n[simulation]' + body[1].split("[simulation]")[1],
        encoding="utf-8",
    )
    assert (
        main(
            ["compare", str(path), "--controllers", "smc,paper-ppt", "--out", str(tmp_path / "cmp")]
        )
        == 0
    )
    page = (tmp_path / "cmp" / "comparison.md").read_text(encoding="utf-8")
    assert "None" not in page and "each law's own ts" in page
