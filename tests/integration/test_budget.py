"""The budget model: estimates before anything is allocated, refusals naming the option,
streamed outputs, and resident memory against the estimate for a large run."""

import json
import subprocess
import sys
import tomllib
from pathlib import Path

import numpy as np
import pytest

from prescribed.cli import main
from prescribed.scenario import load_scenario, packaged_scenario
from prescribed.sim import result as result_module
from prescribed.study.budget import run_estimate

ACCEL = packaged_scenario("paper-ts6-accel")


def _scenario_file(tmp_path, duration, name="s.toml", rotors=False):
    text = ACCEL.read_text().replace("duration = 30.0", f"duration = {duration:.1f}")
    if rotors:
        text = (
            packaged_scenario("paper-ts6-accel-rotors")
            .read_text()
            .replace("duration = 30.0", f"duration = {duration:.1f}")
        )
    path = tmp_path / name
    path.write_text(text)
    return path


@pytest.mark.parametrize("rotors", [False, True])
def test_the_estimate_bounds_what_run_writes(tmp_path, rotors):
    path = _scenario_file(tmp_path, 12.0, rotors=rotors)
    estimate = run_estimate(load_scenario(path))
    assert main(["run", str(path), "--out", str(tmp_path / "o")]) == 0
    written = sum(f.stat().st_size for f in (tmp_path / "o").iterdir())
    assert 0.5 * estimate.output <= written <= estimate.output  # an upper bound, not a guess


def test_chunked_csv_is_the_one_shot_table(tmp_path, monkeypatch):
    sc = load_scenario(_scenario_file(tmp_path, 7.0))
    batch = sc.simulate(initial=np.tile(sc.initial, (3, 1)))
    monkeypatch.setattr(result_module, "CSV_CHUNK_ROWS", 3000)  # chunks split every run
    batch.save(tmp_path / "b")
    assert (tmp_path / "b" / "trajectory.csv").read_text() == batch.to_pandas().to_csv(index=False)
    single = sc.simulate()
    single.save(tmp_path / "s")
    one_shot = single.to_pandas().drop(columns="run").to_csv(index=False)
    assert (tmp_path / "s" / "trajectory.csv").read_text() == one_shot


def test_run_validate_and_compare_refuse_beyond_the_budget(tmp_path, capsys):
    path = _scenario_file(tmp_path, 30.0)
    for argv in (
        ["run", str(path), "--out", str(tmp_path / "o"), "--max-output", "0.001"],
        ["validate", str(path), "--max-output", "0.001"],
        [
            "compare",
            str(path),
            "--controllers",
            "paper-ppt,smc",
            "--out",
            str(tmp_path / "c"),
            "--max-memory",
            "0.01",
        ],
    ):
        assert main(argv) == 2
        err = capsys.readouterr().err.strip().splitlines()
        assert len(err) == 1 and (
            "--max-output 0.001 GB" in err[0] or "--max-memory 0.01 GB" in err[0]
        ), err
    assert not (tmp_path / "o").exists() and not (tmp_path / "c").exists()  # refused first
    assert main(["validate", str(path)]) == 0
    assert "run needs about" in capsys.readouterr().out
    assert main(["run", str(path), "--out", str(tmp_path / "o"), "--max-output", "nan"]) == 2
    assert "--max-output: must be a positive number of GB" in capsys.readouterr().err


def test_a_sweep_is_refused_before_its_first_chunk(tmp_path, capsys):
    doc = tomllib.loads(packaged_scenario("paper-ts6-accel").read_text())
    sweep = tmp_path / "s.toml"
    sweep.write_text(
        f'runs = 100\ntrajectories = 50\nscenario = "{ACCEL}"\n'
        '[vary]\n"initial.rate" = {uniform = [[-1, -1, -1], [1, 1, 1]]}\n'
    )
    assert doc["duration"] == 30.0
    assert main(["sweep", str(sweep), "--out", str(tmp_path / "o"), "--max-output", "0.1"]) == 2
    err = capsys.readouterr().err
    assert "this sweep would write about" in err and "lower runs, trajectories" in err
    assert not (tmp_path / "o").exists()


@pytest.mark.parametrize(
    ("key", "values"), [("duration", [1.0, 400.0]), ("simulation.dt", [0.01, 0.00025])]
)
def test_a_grid_is_costed_at_every_cell_not_run_0(tmp_path, capsys, key, values):
    from prescribed.study.budget import sweep_estimate
    from prescribed.study.sweep import load_sweep

    sweep = tmp_path / "s.toml"
    base = _scenario_file(tmp_path, 30.0, "base.toml")
    base.write_text(base.read_text().replace("ts = 6.0", "ts = 0.5"))  # ≤ every duration
    sweep.write_text(
        f'runs = 2\ntrajectories = 4\nscenario = "{base}"\n[grid]\n"{key}" = {values}\n'
    )
    loaded = load_sweep(sweep)
    first = run_estimate(loaded.scenario(loaded.values(0)))
    assert 4 * first.output < 0.05e9 and 4 * first.memory < 0.05e9  # run 0 alone fits
    assert sweep_estimate(loaded).output > 0.05e9  # the kept runs of the second cell do not
    out = tmp_path / "o"
    assert (
        main(
            ["sweep", str(sweep), "--out", str(out), "--max-output", "0.05", "--max-memory", "0.05"]
        )
        == 2
    )
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "this sweep would" in err[0], err
    assert "--max-memory 0.05 GB" in err[0] or "--max-output 0.05 GB" in err[0]
    assert not out.exists()  # refused before anything was allocated or written


def _peak_rss_mb(argv) -> float:
    code = (
        "import resource, subprocess, sys; subprocess.run(sys.argv[1:], check=True, "
        "capture_output=True); print(resource.getrusage(resource.RUSAGE_CHILDREN)"
        ".ru_maxrss / 1e3)"
    )
    out = subprocess.run(
        [sys.executable, "-c", code, *argv], capture_output=True, text=True, check=True, timeout=600
    )
    return float(out.stdout.strip())


def test_resident_memory_of_a_large_run_is_within_its_estimate(tmp_path):
    """Peak RSS of `prescribed run` grows with the run by at most 1.5× the estimate's growth."""
    small, large = (
        _scenario_file(tmp_path, 10.0, "small.toml"),
        _scenario_file(tmp_path, 1000.0, "large.toml"),
    )
    cli = [sys.executable, "-m", "prescribed", "run"]
    rss_small = _peak_rss_mb([*cli, str(small), "--out", str(tmp_path / "a")])
    rss_large = _peak_rss_mb([*cli, str(large), "--out", str(tmp_path / "b")])
    grown = (
        run_estimate(load_scenario(large)).memory - run_estimate(load_scenario(small)).memory
    ) / 1e6
    assert grown > 100  # a large run: the estimate is well above the process's own noise
    assert rss_large - rss_small <= 1.5 * grown, (rss_small, rss_large, grown)
    metrics = json.loads((tmp_path / "b" / "metrics.json").read_text())
    assert metrics["status"] == "ok" and Path(tmp_path / "b" / "result.npz").is_file()


def test_the_input_size_cap_is_named_and_can_be_raised(tmp_path, capsys):
    big = tmp_path / "big.toml"
    big.write_text(
        'title = "'
        + "x" * 1_500_000
        + '"\n'
        + "\n".join(line for line in ACCEL.read_text().splitlines() if not line.startswith("title"))
    )
    assert main(["validate", str(big)]) == 2
    err = capsys.readouterr().err
    assert "1048576 byte limit" in err and "--max-input" in err
    assert main(["validate", str(big), "--max-input", "2"]) == 0
    for bad in ("0", "nan", "5000"):
        assert main(["validate", str(big), "--max-input", bad]) == 2
        assert "--max-input: must be a number of MiB" in capsys.readouterr().err


def test_a_save_that_fails_midway_leaves_the_old_files_and_no_temporaries(tmp_path, monkeypatch):
    sc = load_scenario(_scenario_file(tmp_path, 7.0))
    first = sc.simulate()
    first.save(tmp_path / "o")
    before = {f.name: f.read_bytes() for f in (tmp_path / "o").iterdir()}

    def broken(self, handle):
        handle.write(b"t,phi\n")
        raise OSError(28, "No space left on device")

    monkeypatch.setattr(result_module.SimResult, "write_csv", broken)
    with pytest.raises(OSError):
        sc.simulate(initial=sc.initial * 0.5).save(tmp_path / "o")
    after = {f.name: f.read_bytes() for f in (tmp_path / "o").iterdir()}
    assert after == before  # the three old files, byte for byte, and nothing else


def test_a_folder_holding_another_commands_output_is_refused_unless_overwrite(tmp_path, capsys):
    path = _scenario_file(tmp_path, 7.0)
    out = tmp_path / "o"
    assert main(["run", str(path), "--out", str(out)]) == 0
    assert main(["compare", str(path), "--controllers", "smc", "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "holds the output of `prescribed run`" in err[0]
    assert "--overwrite" in err[0] and not (out / "comparison.md").exists()
    assert main(["run", str(path), "--out", str(out)]) == 0  # its own kind: rewritten
    assert (
        main(["compare", str(path), "--controllers", "smc", "--out", str(out), "--overwrite"]) == 0
    )
    assert (out / "comparison.md").is_file()


def test_a_hundred_million_runs_are_refused_at_once(tmp_path, capsys):
    sweep = tmp_path / "huge.toml"
    sweep.write_text(
        f'runs = 100000000\nchunk = 1000\nscenario = "{ACCEL}"\n'
        '[vary]\n"initial.rate" = {uniform = [[-1, -1, -1], [1, 1, 1]]}\n'
    )
    assert main(["sweep", str(sweep), "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err
    assert "this sweep would need about 76.80 GB of memory (> --max-memory 4 GB)" in err
    assert not (tmp_path / "o").exists()
