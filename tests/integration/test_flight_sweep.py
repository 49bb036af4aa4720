"""Flight sweeps: each row is its run's own flight, independent of chunking and resume."""

import copy
import dataclasses
import json
import tomllib
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from prescribed.cli import main
from prescribed.scenario import parse_scenario
from prescribed.sim.flight import METRICS
from prescribed.study.flight_summary import SUMMARISED, summarise
from prescribed.study.sweep import load_sweep, run_chunk
from prescribed.study.sweep_exec import run_sweep

SWEEPS = Path(__file__).resolve().parents[2] / "src" / "prescribed" / "sweeps"

#: The blocks of tests/integration/test_flight_batch.py (one compiled loop for all); the
#: wind acts through the parasitic drag, on here.
BASE = """
[scenario]
duration = 1.0
[scenario.plant]
model = "rigid-body"
drag = true
[scenario.vehicle]
preset = "crazyflie"
drag = [2e-3, 2e-3, 4e-3]
[scenario.initial]
position = [1.0, 0.0, 0.0]
[scenario.trajectory]
kind = "circle"
center = [0.0, 0.0, 0.0]
radius = 1.0
frequency = 0.2
[scenario.position]
kind = "se3"
[scenario.controller]
kind = "se3-attitude"
[scenario.wind]
kind = "dryden"
mean = [0.5, 0.0, 0.0]
sigma = [0.3, 0.3, 0.1]
length_scale = [10.0, 10.0, 5.0]
airspeed = 1.0
seed = 3
[scenario.simulation]
dt = 0.001
"""
GAINS = [[6.5, 6.5, 15.0], [4.0, 4.0, 10.0]]


def _sweep_file(folder: Path, runs=3, chunk=2, trajectories=1, vary=None, grid=None):
    vary = (
        vary
        if vary is not None
        else (
            '"initial.position" = { uniform = [[0.7, -0.3, -0.3], [1.3, 0.3, 0.3]] }\n'
            '"vehicle.mass" = { normal = [0.03, 0.001] }\n'
        )
    )
    grid = grid if grid is not None else f'"position.kp" = {GAINS}\n'
    path = folder / "flights.toml"
    path.write_text(
        f"runs = {runs}\nseed = 5\nchunk = {chunk}\ntrajectories = {trajectories}\n"
        f"{BASE}\n[vary]\n{vary}\n[grid]\n{grid}"
    )
    return path


def _base(path: Path) -> dict:
    return tomllib.loads(path.read_text())["scenario"]


def _own_document(base: dict, row) -> dict:
    """Run ``row``'s document, built from its values in runs.parquet and the rule that a
    Dryden wind flies stream ``run`` = the run index."""
    doc = copy.deepcopy(base)
    doc["initial"]["position"] = [row[f"initial.position[{i}]"] for i in range(3)]
    doc["vehicle"]["mass"] = row["vehicle.mass"]
    doc["position"]["kp"] = [row[f"position.kp[{i}]"] for i in range(3)]
    doc["wind"]["run"] = int(row["run"])
    return doc


@pytest.fixture(scope="module")
def swept(tmp_path_factory):
    """A 2 × 3 sweep run by the command: start and mass drawn, a grid over kp."""
    folder = tmp_path_factory.mktemp("flight-sweep")
    path = _sweep_file(folder)
    out = folder / "out"
    assert main(["sweep", str(path), "--out", str(out)]) == 0
    return path, out, pd.read_parquet(out / "runs.parquet")


def test_every_row_is_its_runs_own_flight_bit_for_bit(swept):
    path, out, table = swept
    base = _base(path)
    assert list(table["run"]) == list(range(6))
    assert list(table.columns[-len(METRICS) :]) == list(METRICS)
    for _, row in table.iterrows():
        single = parse_scenario(_own_document(base, row)).simulate().metrics
        assert row["status"] == single["status"] == "ok"
        assert row["message"] == ""
        for name in METRICS:
            assert row[name] == single[name], (row["run"], name)
    assert table["position_rmse"].nunique() == 6
    kept = json.loads((out / "trajectories" / "run-000000" / "metrics.json").read_text())
    assert kept["position_rmse"] == table["position_rmse"][0]
    header = (out / "trajectories" / "run-000000" / "trajectory.csv").read_text().split("\n")[0]
    assert header.startswith("t,x,y,z,")


def test_a_grid_over_a_position_gain_flies_the_same_starts_in_each_cell(swept):
    _, _, table = swept
    for cell, gains in enumerate(GAINS):
        rows = table[table["cell"] == cell]
        assert rows[[f"position.kp[{i}]" for i in range(3)]].to_numpy().tolist() == [gains] * 3
    starts = [f"initial.position[{i}]" for i in range(3)]
    first, second = (table[table["cell"] == c][starts].to_numpy() for c in (0, 1))
    assert np.array_equal(first, second)  # common random numbers across the cells
    assert np.all(np.abs(first - [1.0, 0.0, 0.0]) <= 0.3)


def test_the_summary_agrees_with_the_rows(swept):
    _, out, table = swept
    records = json.loads((out / "summary.json").read_text())
    assert [r["cell"] for r in records] == [0, 1]
    text = (out / "summary.md").read_text()
    for record in records:
        rows = table[(table["cell"] == record["cell"])]
        assert record["runs"] == len(rows) == 3
        assert record["statuses"] == rows["status"].value_counts().to_dict()
        ok = rows[rows["status"] == "ok"]
        for name in SUMMARISED:
            values = ok[name].to_numpy()
            assert record[name]["p50"] == pytest.approx(np.median(values), rel=1e-12)
            assert record[name]["p95"] == pytest.approx(np.percentile(values, 95), rel=1e-12)
            assert record[name]["max"] == values.max()
        assert f"{record['label']} | 3 | ok 3 |" in text
    assert (out / "position_rmse.png").stat().st_size > 0


def test_the_file_does_not_depend_on_the_chunk_size_a_resume_or_the_threads(swept, tmp_path):
    _, out, table = swept
    one = tmp_path / "one"
    whole = run_sweep(
        load_sweep(_sweep_file(tmp_path, chunk=6, trajectories=0)), one, progress=False
    )
    pd.testing.assert_frame_equal(whole, table)
    assert (one / "runs.parquet").read_bytes() == (out / "runs.parquet").read_bytes()
    # a sweep stopped after its first chunk of four, resumed
    sweep = load_sweep(_sweep_file(tmp_path, chunk=4, trajectories=0))
    stopped = tmp_path / "stopped"
    run_sweep(sweep, stopped, progress=False)
    chunks = sorted((stopped / "chunks").glob("*.parquet"))
    assert len(chunks) == 2
    chunks[1].unlink()
    resumed = run_sweep(sweep, stopped, resume=True, progress=False)
    pd.testing.assert_frame_equal(resumed, table)
    assert (stopped / "runs.parquet").read_bytes() == (out / "runs.parquet").read_bytes()
    # one thread through the command
    single = tmp_path / "single"
    path = _sweep_file(tmp_path, chunk=3, trajectories=0)
    assert main(["sweep", str(path), "--out", str(single), "--workers", "1"]) == 0
    assert (single / "runs.parquet").read_bytes() == (out / "runs.parquet").read_bytes()


def test_a_dryden_wind_flies_the_run_index_unless_the_sweep_sets_its_run(tmp_path):
    sweep = load_sweep(_sweep_file(tmp_path))
    assert [sweep.document(i)[0]["wind"]["run"] for i in range(6)] == list(range(6))
    assert "run" not in sweep.base["wind"]  # the base document is left as it is
    fixed = load_sweep(_sweep_file(tmp_path, grid='"wind.run" = [4]\n'))
    assert [fixed.document(i)[0]["wind"]["run"] for i in range(3)] == [4, 4, 4]


@pytest.mark.parametrize(
    "vary, grid, key, rule",
    [
        ('"vehicle.mas" = { uniform = [0.02, 0.04] }', "", "vehicle.mas", "run 0: unknown key"),
        ('"wnd.seed" = { choice = [1, 2] }', "", "wnd.seed", "run 0: unknown key"),
        ('"wind.seed" = { uniform = [0.0, 5.0] }', "", "wind.seed", "run 0:"),
        ('"vehicle.mass" = { uniform = [-0.02, -0.01] }', "", "vehicle.mass", "run 0:"),
        ("", '"position.kp" = [[1.0, 2.0]]', "grid.position.kp", "run 0:"),
    ],
)
def test_bad_flight_sweeps_exit_2_naming_the_key_and_the_run(
    tmp_path, capsys, vary, grid, key, rule
):
    path = _sweep_file(tmp_path, vary=vary, grid=grid)
    assert main(["sweep", str(path), "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1
    assert f"{path}: {key}: {rule}" in err[0]
    assert not (tmp_path / "o").exists()


def test_an_attitude_key_in_a_flight_sweep_is_refused_naming_it(tmp_path, capsys):
    path = _sweep_file(tmp_path, vary='"plant.inertia" = { choice = [[0.01, 0.01, 0.02]] }')
    assert main(["sweep", str(path), "--out", str(tmp_path / "o")]) == 2
    assert "plant.inertia: run 0: unknown key" in capsys.readouterr().err


def test_the_shipped_flight_sweep_flies_a_small_budget_of_its_runs():
    sweep = load_sweep(SWEEPS / "flight-circle-starts.toml")
    assert sweep.flight and sweep.cell_count == 2
    small = dataclasses.replace(sweep, runs=2, base={**sweep.base, "duration": 1.0})
    table = run_chunk(small, 0, small.total)
    assert list(table["status"]) == ["ok"] * 4
    starts = table[[f"initial.position[{i}]" for i in range(3)]].to_numpy()
    assert np.all(np.abs(starts - [1.0, 0.0, 0.0]) <= 0.3)
    assert [small.document(i)[0]["wind"]["run"] for i in range(4)] == [0, 1, 2, 3]
    # runs 0 and 2 fly the same start in other winds (a stronger field, another run)
    assert table["position_rmse"].nunique() == 4
    records = summarise(table, small)  # cells named by what differs between them
    assert [r["label"] for r in records] == [
        f"wind.sigma = {w['sigma']}" for w in sweep.grid["wind"]
    ]
    assert [r["statuses"] for r in records] == [{"ok": 2}, {"ok": 2}]


def test_each_run_meets_its_own_dryden_field(tmp_path):
    """The same start, mass and gain: the runs differ by their wind's run alone, and a
    sweep that fixes wind.run flies one field."""
    same = '"vehicle.mass" = { choice = [0.03] }\n'
    table = run_chunk(
        load_sweep(_sweep_file(tmp_path, vary=same, grid='"position.kp" = [[6.5, 6.5, 15.0]]\n')),
        0,
        3,
    )
    assert table["position_rmse"].nunique() == 3
    fixed = load_sweep(_sweep_file(tmp_path, vary=same, grid='"wind.run" = [4]\n'))
    assert run_chunk(fixed, 0, 3)["position_rmse"].nunique() == 1


def test_each_run_draws_its_own_sensor_noise_unless_the_sweep_sets_its_run(tmp_path):
    """One start, mass, gain and wind: noisy runs differ by their noise stream alone, each
    row is the flight of its document (sensors.run = the run index), and a sweep that
    fixes sensors.run flies one stream; noiseless documents get no sensors.run."""
    noisy = '"vehicle.mass" = { choice = [0.03] }\n"sensors.rate_noise" = { choice = [0.02] }\n'
    sweep = load_sweep(_sweep_file(tmp_path, vary=noisy, grid='"wind.run" = [4]\n'))
    documents = [sweep.document(i)[0] for i in range(3)]
    assert [d["sensors"]["run"] for d in documents] == [0, 1, 2]
    table = run_chunk(sweep, 0, 3)
    assert table["attitude_rmse"].nunique() == 3
    for i, document in enumerate(documents):
        single = parse_scenario(document).simulate().metrics
        for name in METRICS:
            assert table[name][i] == single[name], (i, name)
    fixed = load_sweep(
        _sweep_file(tmp_path, vary=noisy, grid='"wind.run" = [4]\n"sensors.run" = [7]\n')
    )
    assert run_chunk(fixed, 0, 3)["attitude_rmse"].nunique() == 1
    quiet = load_sweep(_sweep_file(tmp_path))
    assert "sensors" not in quiet.document(0)[0]


def test_the_budget_costs_each_kept_flight_at_its_own_record(tmp_path):
    from prescribed.study.budget import flight_estimate, sweep_estimate

    one, two = (load_sweep(_sweep_file(tmp_path, trajectories=k)) for k in (1, 2))
    kept = flight_estimate(two.parse(two.document(1)[0]))
    columns = 27 + 4  # COLUMNS and the four rotor speeds, 1001 rows of a 1 s flight at 1 kHz
    assert kept.output == 1001 * columns * (25 + 8) + 11 * 32
    assert sweep_estimate(two).output - sweep_estimate(one).output == kept.output
