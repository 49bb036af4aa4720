"""Hostile input files: special files, huge files and deep nesting give one line and exit 2."""

import os
import subprocess
import sys
from pathlib import Path

import pytest

from prescribed.cli import main
from prescribed.scenario.document import MAX_DOCUMENT_BYTES, MAX_NESTING, read_document

SCENARIOS = Path(__file__).resolve().parents[2] / "src" / "prescribed" / "scenarios"
CLI = [sys.executable, "-m", "prescribed.cli"]


def _one_error_line(proc_or_err):
    err = proc_or_err if isinstance(proc_or_err, str) else proc_or_err.stderr
    lines = err.splitlines()
    assert len(lines) == 1 and lines[0].startswith("prescribed: error: "), err
    assert "Traceback" not in err
    return lines[0]


@pytest.mark.parametrize("command", ["validate", "run"])
def test_special_files_are_refused_without_reading_them(tmp_path, command):
    fifo = tmp_path / "fifo.toml"
    os.mkfifo(fifo)
    cases = {"/dev/zero": "a character device", str(fifo): "a FIFO", str(tmp_path): "a directory"}
    for path, kind in cases.items():
        args = [*CLI, command, path] + (["--out", str(tmp_path / "o")] if command == "run" else [])
        proc = subprocess.run(args, capture_output=True, text=True, timeout=120)
        assert proc.returncode == 2, proc.stderr
        line = _one_error_line(proc)
        assert path in line and kind in line and "not a regular file" in line, line
    assert not (tmp_path / "o").exists()


def test_a_file_over_the_size_cap_is_refused(tmp_path, capsys):
    text = (SCENARIOS / "paper-ts6-accel.toml").read_text()
    path = tmp_path / "big.toml"
    path.write_text(text + "#" * (MAX_DOCUMENT_BYTES - len(text.encode())) + "\n")
    assert main(["validate", str(path)]) == 2
    line = _one_error_line(capsys.readouterr().err)
    assert f"larger than the {MAX_DOCUMENT_BYTES} byte limit" in line and str(path) in line
    path.write_text(text + "#" * (MAX_DOCUMENT_BYTES - len(text.encode()) - 1) + "\n")
    assert main(["validate", str(path)]) == 0  # exactly at the cap is read


def test_a_500_deep_array_or_inline_table_is_a_scenario_error(tmp_path):
    text = (SCENARIOS / "paper-ts6-accel.toml").read_text()
    deep = {
        "array": "title = " + "[" * 500 + "]" * 500,
        "inline": "title = " + "{a = " * 500 + "1" + "}" * 500,
    }
    for name, line in deep.items():
        path = tmp_path / f"{name}.toml"
        path.write_text(line + "\n" + text.split("\n", 1)[1])
        proc = subprocess.run(
            [*CLI, "validate", str(path)], capture_output=True, text=True, timeout=120
        )
        assert proc.returncode == 2
        assert f"nest deeper than {MAX_NESTING} levels" in _one_error_line(proc)


def test_brackets_in_strings_and_comments_do_not_count(tmp_path):
    path = tmp_path / "s.toml"
    path.write_text(
        's = "' + "[" * 500 + '"\n'
        "l = '" + "{" * 500 + "'\n"
        'm = """\n' + "[" * 300 + '\\"""\n"""\n'
        "n = '''" + "{" * 300 + "'''\n"
        "# " + "[" * 300 + "\n"
        "a = " + "[" * MAX_NESTING + "]" * MAX_NESTING + "\n"
    )
    document = read_document(path)
    assert document["s"] == "[" * 500 and document["n"] == "{" * 300


def test_deep_dotted_keys_and_table_headers_are_refused(tmp_path, capsys):
    base = (SCENARIOS / "paper-ts6-accel.toml").read_text()
    (tmp_path / "base.toml").write_text(base)
    sweep = tmp_path / "sweep.toml"
    sweep.write_text("runs = 2\n[scenario" + ".a" * 1500 + "]\nx = 1\n")
    proc = subprocess.run(
        [*CLI, "sweep", str(sweep), "--out", str(tmp_path / "o")],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert proc.returncode == 2
    assert _one_error_line(proc) == (
        f"prescribed: error: {sweep}: scenario: nests deeper than {MAX_NESTING} levels"
    )
    assert not (tmp_path / "o").exists()
    scenario = tmp_path / "dotted.toml"
    scenario.write_text(base + "\n[extra]\n" + "x" + ".a" * 1500 + " = 1\n")
    assert main(["validate", str(scenario)]) == 2
    assert "nests deeper than" in _one_error_line(capsys.readouterr().err)
    sweep.write_text(
        'runs = 2\nscenario = "base.toml"\n[vary]\n"initial'
        + ".a" * 1500
        + '" = { choice = [1.0] }\n'
    )
    assert main(["sweep", str(sweep), "--out", str(tmp_path / "o")]) == 2
    assert "scenario.initial.a: unknown key" in _one_error_line(capsys.readouterr().err)


def test_a_sweep_whose_base_scenario_is_a_special_file(tmp_path, capsys):
    sweep = tmp_path / "sweep.toml"
    sweep.write_text('runs = 2\nscenario = "/dev/zero"\n')
    assert main(["sweep", str(sweep), "--out", str(tmp_path / "o")]) == 2
    line = _one_error_line(capsys.readouterr().err)
    assert "scenario: cannot read /dev/zero: a character device" in line
