"""Sweeps: determinism across workers and chunking, resume after a kill, Dask, statuses."""

import json
import re
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from prescribed.cli import main
from prescribed.study.sweep import load_sweep
from prescribed.study.sweep_exec import run_sweep
from tests.requirements import require_extra

SCENARIOS = Path(__file__).resolve().parents[2] / "src" / "prescribed" / "scenarios"


def _sweep_file(tmp_path, runs=6, chunk=4, duration=2.0, extra="", name="s.toml"):
    scenario = (SCENARIOS / "paper-ts6-accel.toml").read_text()
    scenario = scenario.replace("duration = 30.0", f"duration = {duration}")
    scenario = scenario.replace("ts = 6.0", "ts = 1.5")
    (tmp_path / "base.toml").write_text(scenario)
    text = f"""
runs = {runs}
seed = 11
chunk = {chunk}
scenario = "base.toml"
[vary]
"initial.attitude" = {{ uniform = [[-1.0, -1.2, -1.0], [1.0, 1.2, 1.0]] }}
"initial.rate" = {{ uniform = [[-2.0, -2.0, -2.0], [2.0, 2.0, 2.0]] }}
"sensors.rate_noise" = {{ choice = [0.0, 0.01] }}
[grid]
"disturbance.enters" = ["torque", "acceleration"]
{extra}"""
    path = tmp_path / name
    path.write_text(text)
    return path


def test_same_seed_same_rows_whatever_the_workers_and_chunks(tmp_path):
    tables = []
    for i, (chunk, workers) in enumerate([(4, 1), (4, 2), (5, 2), (12, None)]):
        path = _sweep_file(tmp_path, chunk=chunk, name=f"s{i}.toml")
        tables.append(
            run_sweep(load_sweep(path), tmp_path / f"o{i}", workers=workers, progress=False)
        )
    for t in tables[1:]:
        pd.testing.assert_frame_equal(tables[0], t)
    first = (tmp_path / "o0" / "runs.parquet").read_bytes()
    assert all((tmp_path / f"o{i}" / "runs.parquet").read_bytes() == first for i in (1, 2, 3))
    t = tables[0]
    assert list(t["run"]) == list(range(12)) and set(t["cell"]) == {0, 1}
    # common random numbers: both cells see the same sampled initial states
    cols = [f"initial.attitude[{i}]" for i in range(3)]
    assert np.array_equal(t.loc[t.cell == 0, cols].to_numpy(), t.loc[t.cell == 1, cols].to_numpy())
    assert t["initial.attitude[1]"].abs().max() <= 1.2


def test_resume_after_a_killed_sweep_gives_the_uninterrupted_rows(tmp_path):
    path = _sweep_file(tmp_path, runs=100, chunk=4, duration=3.0)  # 50 chunks
    reference = run_sweep(load_sweep(path), tmp_path / "full", progress=False)
    out = tmp_path / "killed"
    proc = subprocess.Popen(
        [sys.executable, "-m", "prescribed.cli", "sweep", str(path), "--out", str(out)],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
    )
    deadline = time.time() + 120
    while time.time() < deadline and len(list((out / "chunks").glob("*.parquet"))) < 3:
        time.sleep(0.05)
    proc.send_signal(signal.SIGKILL)
    proc.wait()
    written = len(list((out / "chunks").glob("*.parquet")))
    assert 0 < written < 50, written  # killed mid-sweep
    assert not (out / "runs.parquet").exists()
    assert main(["sweep", str(path), "--out", str(out)]) == 2  # refuses without --resume
    assert main(["sweep", str(path), "--out", str(out), "--resume"]) == 0
    resumed = pd.read_parquet(out / "runs.parquet")
    pd.testing.assert_frame_equal(reference, resumed)
    assert resumed["run"].is_unique and len(resumed) == 200


def test_dask_local_cluster_equals_local(tmp_path):
    require_extra("dask", "dask", "distributed")
    path = _sweep_file(tmp_path, runs=4, chunk=3)
    local = run_sweep(load_sweep(path), tmp_path / "local", progress=False)
    dask = run_sweep(load_sweep(path), tmp_path / "dask", dask="local", workers=2, progress=False)
    pd.testing.assert_frame_equal(local, dask)


def test_diverging_and_invalid_runs_are_recorded_and_the_sweep_goes_on(tmp_path):
    extra = '"controller.eta2" = [2.32, 1e4]\n'
    path = _sweep_file(tmp_path, runs=3, chunk=5, extra=extra)
    text = path.read_text().replace(
        '"sensors.rate_noise" = { choice = [0.0, 0.01] }',
        '"sensors.rate_noise" = { choice = [0.0, 0.01] }\n'
        '"simulation.dt" = { choice = [0.001, 0.01] }\n'
        '"plant.inertia" = { normal = [[0.039, 0.039, 0.071], '
        "[0.05, 0.05, 0.05]] }",
    )
    path.write_text(text)
    table = run_sweep(load_sweep(path), tmp_path / "o", progress=False)
    assert len(table) == 12
    assert "diverged" in set(table["status"])
    invalid = table[table["status"] == "invalid"]
    assert len(invalid) > 0 and invalid["message"].str.contains("plant.inertia").all()
    assert (table["status"] == "ok").any()


def test_cli_sweep_writes_parquet_certificate_and_trajectories(tmp_path):
    path = _sweep_file(tmp_path, runs=5, chunk=3, extra="")
    path.write_text("trajectories = 2\n" + path.read_text())
    out = tmp_path / "o"
    assert main(["sweep", str(path), "--out", str(out)]) == 0
    table = pd.read_parquet(out / "runs.parquet")
    records = json.loads((out / "certificate.json").read_text())
    for rec in records:
        cell = table[table["cell"] == rec["cell"]]
        ok = (cell["status"] == "ok") & (cell["error_at_ts"] <= 0.01)
        assert rec["success"] == int(ok.sum()) and rec["runs"] == len(cell)
    assert (out / "certificate.md").read_text().count("| disturbance.enters") == 2
    for stem in ("settling", "error_at_ts", "peak_torque", "settling_vs_initial_error"):
        assert (out / f"{stem}.png").stat().st_size > 1000
    kept = pd.read_csv(out / "trajectories" / "run-000001" / "trajectory.csv")
    assert len(kept) == 2001
    m = json.loads((out / "trajectories" / "run-000001" / "metrics.json").read_text())
    # the kept run is the sweep's run, recorded on the kernel (the row comes from the lanes)
    assert m["status"] == table.loc[1, "status"]
    assert m["iae"] == pytest.approx(table.loc[1, "iae"], rel=1e-9)


def test_run_sweep_keeps_the_trajectories_the_file_asks_for(tmp_path):
    """The library does what the command does: trajectories = N keeps the first N runs."""
    path = _sweep_file(tmp_path, runs=3, chunk=3, extra="")
    path.write_text("trajectories = 1\n" + path.read_text())
    table = run_sweep(load_sweep(path), tmp_path / "o", progress=False)
    kept = sorted(p.name for p in (tmp_path / "o" / "trajectories").iterdir())
    assert kept == ["run-000000"]
    m = json.loads((tmp_path / "o" / "trajectories" / "run-000000" / "metrics.json").read_text())
    assert m["iae"] == pytest.approx(table.loc[0, "iae"], rel=1e-9)


@pytest.mark.parametrize(
    ("text", "field"),
    [
        ("runs = 0\nscenario = 'base.toml'\n", "runs"),
        ("runs = 2\nscenario = 'missing.toml'\n", "scenario"),
        ("runs = 2\nscenario = 'base.toml'\nspeed = 1\n", "speed"),
        (
            "runs = 2\nscenario = 'base.toml'\n[vary]\n'initial.attitude' = { uniform = [1, 0] }\n",
            "vary.initial.attitude",
        ),
        (
            "runs = 2\nscenario = 'base.toml'\n[vary]\n'controller.ts' = { beta = [1, 2] }\n",
            "vary.controller.ts",
        ),
        (
            "runs = 2\nscenario = 'base.toml'\n[vary]\n'controller.gain' = { choice = [1, 2] }\n",
            "controller.gain",
        ),
        ("runs = 2\nscenario = 'base.toml'\n[grid]\n'controller.ts' = []\n", "grid.controller.ts"),
    ],
)
def test_bad_sweep_files_exit_2_naming_the_field(tmp_path, capsys, text, field):
    _sweep_file(tmp_path)  # writes base.toml
    path = tmp_path / "bad.toml"
    path.write_text(text)
    assert main(["sweep", str(path), "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and field in err[0], err


def test_varying_the_plant_inertia_keeps_the_controller_model_nominal(tmp_path):
    path = _sweep_file(tmp_path, runs=2, chunk=4)
    path.write_text(path.read_text() + '"plant.inertia" = [[0.05, 0.05, 0.09]]\n')
    sweep = load_sweep(path)
    from prescribed.scenario import parse_scenario

    sc = parse_scenario(sweep.document(0)[0])
    assert np.allclose(np.diag(sc.plant.inertia), [0.05, 0.05, 0.09])
    assert np.allclose(np.diag(sc.controller.inertia), [0.039, 0.039, 0.071])


USER_LAWS = """
from dataclasses import dataclass, field

import numpy as np

import prescribed as ps


@ps.law
@dataclass(frozen=True)
class PlainInertia:
    inertia: np.ndarray = field(default_factory=lambda: np.array([1.0, 2.0, 3.0]))

    @staticmethod
    def torque(t, x, ref, p, memory, tau):
        for i in range(3):
            tau[i] = -p.inertia[i] * (x[i] - ref[i]) - x[3 + i]


@ps.law
@dataclass(frozen=True)
class MarkedModel:
    model: np.ndarray = ps.from_plant("inertia")

    @staticmethod
    def torque(t, x, ref, p, memory, tau):
        for i in range(3):
            tau[i] = -p.model[i, i] * (x[i] - ref[i]) - x[3 + i]
"""


@pytest.mark.parametrize(
    ("kind", "field", "expected"),
    [
        ("user_sweep_laws:PlainInertia", "inertia", [1.0, 2.0, 3.0]),  # its own default
        ("user_sweep_laws:MarkedModel", "model", [0.039, 0.039, 0.071]),  # the nominal plant
    ],
)
def test_only_from_plant_fields_keep_the_nominal_vehicle_in_a_sweep(
    tmp_path, kind, field, expected
):
    """No field name is special: a varied plant inertia leaves a plain field named ``inertia``
    at its own default, and a field of any name that reads ps.from_plant("inertia") at the
    base scenario's inertia (the law's model stays nominal)."""
    (tmp_path / "user_sweep_laws.py").write_text(USER_LAWS)
    path = _sweep_file(tmp_path, runs=2, chunk=4)
    base = (tmp_path / "base.toml").read_text()
    base = re.sub(r"\[controller\][^\[]*", f'[controller]\nkind = "{kind}"\n\n', base)
    (tmp_path / "base.toml").write_text(base)
    path.write_text(path.read_text() + '"plant.inertia" = [[0.05, 0.05, 0.09]]\n')
    from prescribed.scenario import parse_scenario

    sweep = load_sweep(path)
    sc = parse_scenario(sweep.document(0)[0], folder=tmp_path)
    assert np.allclose(np.diag(sc.plant.inertia), [0.05, 0.05, 0.09])
    value = np.asarray(getattr(sc.controller, field))
    assert np.allclose(np.diag(value) if value.ndim == 2 else value, expected)


def test_shipped_sweeps_load():
    root = SCENARIOS.parent / "sweeps"
    files = sorted(root.glob("*.toml"))
    assert files
    for path in files:
        sweep = load_sweep(path)
        assert sweep.total == sweep.runs * len(sweep.cells) >= 1000


def test_certificate_reads_each_runs_own_ts_when_ts_varies(tmp_path):
    from prescribed.study.certificate import summarise

    path = _sweep_file(tmp_path, runs=6, chunk=6)
    path.write_text(
        path.read_text().replace("[grid]", '"controller.ts" = { choice = [0.5, 1.5] }\n[grid]')
    )
    sweep = load_sweep(path)
    table = run_sweep(sweep, tmp_path / "o", progress=False)
    records = summarise(table, sweep, 0.01, 1.5)
    for rec in records:
        cell = table[(table["cell"] == rec["cell"]) & (table["status"] == "ok")]
        expected = int((cell["reach_time"] <= cell["controller.ts"]).sum())
        assert rec["reached_by_ts"] == expected


def test_huge_grids_are_never_listed_and_runs_times_cells_is_bounded(tmp_path, capsys):
    ten = [1.0 + 0.1 * i for i in range(10)]
    values = {
        key: ten for key in ("controller.eta1", "controller.eta2", "controller.c1", "controller.c2")
    }
    values.update(
        {
            "metrics.tol": [0.01 * (i + 1) for i in range(10)],
            "plant.gimbal_margin": [0.01 * (i + 1) for i in range(10)],
            "sensors.seed": list(range(10)),
            "sensors.delay": list(range(10)),
        }
    )
    grid = "\n".join(f'"{k}" = {v}' for k, v in values.items())  # 8 keys, 10^8 cells
    path = _sweep_file(tmp_path, runs=1)
    text = path.read_text().replace('"disturbance.enters" = ["torque", "acceleration"]', grid)
    path.write_text(text)
    started = time.perf_counter()
    sweep = load_sweep(path)
    assert sweep.cell_count == 10**8 and sweep.total == 10**8
    last = sweep.document(sweep.total - 1)[1]
    assert last["sensors.seed"] == 9 and last["controller.c1"] == ten[-1]
    assert time.perf_counter() - started < 5.0  # no list of 10^8 cells was built
    path.write_text(text.replace("runs = 1\n", "runs = 2\n"))
    assert main(["sweep", str(path), "--out", str(tmp_path / "o")]) == 2
    assert "runs: runs × grid cells = 2e+08 exceeds the limit" in capsys.readouterr().err


def test_an_adaptive_cell_inside_the_grid_is_an_invalid_run(tmp_path):
    from prescribed.study.sweep import prepare_chunk

    path = _sweep_file(tmp_path, runs=2, extra='"simulation.method" = ["rk4", "adaptive", "rk3"]')
    sweep = load_sweep(path)
    rows = prepare_chunk(sweep, 0, sweep.total).rows()
    adaptive = [r for r in rows.values() if r["simulation.method"] == "adaptive"]
    assert len(adaptive) == 4 and {r["status"] for r in adaptive} == {"invalid"}
    assert all(r["message"].startswith("simulation.method: ") for r in adaptive)  # no traceback


def test_a_key_that_does_not_exist_in_any_grid_cell_is_refused_at_load(tmp_path, capsys):
    path = _sweep_file(tmp_path, runs=2)
    text = path.read_text().replace(
        '"disturbance.enters" = ["torque", "acceleration"]',
        'controller = [{ kind = "paper-ppt", ts = 1.5 }, { kind = "paper-ppt", kq = 3.0 },'
        ' { kind = "backstepping" }]',
    )
    path.write_text(text)
    assert main(["sweep", str(path), "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err
    assert "grid.controller: unknown key for kind 'paper-ppt'" in err


def _packed_bytes(sc) -> bytes:
    """Every record a scenario packs into (what the loops read), as bytes."""
    from prescribed.sim.metrics import MetricSpec
    from prescribed.sim.simulate import pack

    batch = pack(
        sc.plant,
        sc.controller,
        sc.reference,
        sc.disturbance,
        sc.initial,
        MetricSpec(tol=sc.tol),
        sc.actuator,
        sc.sensors,
    )
    parts = [np.ascontiguousarray(array).tobytes() for array in batch.inputs]
    return b"".join(parts) + repr((sc.method, sc.duration, sc.tol)).encode()


@pytest.mark.parametrize("attitude", ["attitude", "quaternion"])
def test_each_runs_scenario_is_its_document_parsed(tmp_path, attitude):
    from prescribed.scenario import parse_scenario

    path = _sweep_file(tmp_path, runs=5, chunk=5)
    text = path.read_text().replace('"sensors.rate_noise" = { choice = [0.0, 0.01] }\n', "")
    if attitude == "quaternion":
        text = text.replace(
            '"initial.attitude" = { uniform = [[-1.0, -1.2, -1.0], [1.0, 1.2, 1.0]] }',
            '"initial.quaternion" = { uniform_rotation = true }',
        )
    path.write_text(text + '"controller.ts" = [1.5, 1.0]\n')
    sweep = load_sweep(path)
    assert sweep.cell_count == 4
    for index in [*range(sweep.total), 3, 0, 19]:  # runs of a cell met again after others
        values = sweep.values(index)
        fast = sweep.scenario(values)
        full = parse_scenario(sweep.document(index)[0], folder=sweep.folders)
        assert fast.initial.shape == (7 if attitude == "quaternion" else 6,)
        assert np.array_equal(fast.initial, full.initial)
        assert _packed_bytes(fast) == _packed_bytes(full)


def test_an_invalid_initial_state_in_a_parsed_cell_is_named_as_the_full_parse_names_it(tmp_path):
    from prescribed.errors import ScenarioError

    sweep = load_sweep(_sweep_file(tmp_path, runs=3, chunk=3))
    sweep.scenario(sweep.values(0))  # the cell's scenario is kept
    values = {**sweep.values(1), "initial.rate": [0.0, float("nan"), 0.0]}
    with pytest.raises(ScenarioError) as info:
        sweep.scenario(values)
    assert info.value.field.startswith("initial.rate")


def test_uniform_and_normal_draw_what_numpy_draws():
    from prescribed.study.sweep import Distribution

    for lo, hi in [([-1.0, -1.2, -1.0], [1.0, 1.2, 1.0]), (-0.5, 2.0), ([0.0, 1.0], 3.0)]:
        for kind, numpy_draw in (("uniform", "uniform"), ("normal", "normal")):
            dist = Distribution(**{kind: (lo, hi)})
            for seed in range(200):
                mine = dist.draw(np.random.default_rng(seed))
                theirs = getattr(np.random.default_rng(seed), numpy_draw)(
                    lo, hi, np.broadcast(np.asarray(lo), np.asarray(hi)).shape
                ).tolist()
                assert mine == theirs


def test_a_pickled_sweep_leaves_its_caches_behind_and_draws_the_same(tmp_path):
    import pickle

    from prescribed.study.sweep import prepare_chunk

    sweep = load_sweep(_sweep_file(tmp_path, runs=3, chunk=3))
    sweep.provenance()  # computed once, kept
    copy = pickle.loads(pickle.dumps(sweep))
    assert not [key for key in copy.__dict__ if key.startswith("_")]
    assert all(copy.values(i) == sweep.values(i) for i in range(sweep.total))
    assert prepare_chunk(copy, 0, sweep.total).rows() == prepare_chunk(sweep, 0, sweep.total).rows()


def test_a_grid_over_the_whole_initial_table_wins_over_sampled_fields_in_any_chunk(tmp_path):
    from prescribed.scenario import parse_scenario
    from prescribed.study.sweep import prepare_chunk

    path = _sweep_file(tmp_path, runs=4, chunk=4)
    text = path.read_text().replace('"sensors.rate_noise" = { choice = [0.0, 0.01] }\n', "")
    text = text.replace(
        '"disturbance.enters" = ["torque", "acceleration"]',
        '"initial" = [{ attitude = [0.1, 0.2, 0.3], rate = [0.0, 0.0, 0.0] },'
        " { attitude = [-0.2, 0.1, 0.0], rate = [0.5, 0.0, 0.0] }]",
    )
    path.write_text(text)
    sweep = load_sweep(path)
    for index in range(sweep.total):
        full = parse_scenario(sweep.document(index)[0], folder=sweep.folders)
        assert np.array_equal(sweep.scenario(sweep.values(index)).initial, full.initial)
        assert full.initial[0] in (0.1, -0.2)  # the grid's table, not the sampled attitude
    whole = prepare_chunk(load_sweep(path), 0, sweep.total).rows()
    for start in (1, 3, 5):  # a chunk starting inside a cell
        part = prepare_chunk(load_sweep(path), start, sweep.total).rows()
        assert all(part[i] == whole[i] for i in part)


def test_a_uniform_range_that_overflows_is_refused_naming_the_key(tmp_path, capsys):
    path = _sweep_file(tmp_path, runs=2)
    path.write_text(
        path.read_text().replace(
            '"sensors.rate_noise" = { choice = [0.0, 0.01] }',
            '"sensors.rate_noise" = { uniform = [-1e308, 1e308] }',
        )
    )
    assert main(["sweep", str(path), "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err
    assert "vary.sensors.rate_noise" in err and "hi − lo finite" in err
    assert "Traceback" not in err


def test_a_sweep_with_workers_gives_back_the_callers_numba_thread_count(tmp_path):
    import numba

    before = numba.get_num_threads()
    numba.set_num_threads(1)
    try:
        path = _sweep_file(tmp_path)
        run_sweep(load_sweep(path), tmp_path / "out", workers=2, progress=False)
        assert numba.get_num_threads() == 1
    finally:
        numba.set_num_threads(before)


def test_a_sweep_that_fails_mid_way_gives_back_the_callers_numba_thread_count(
    tmp_path, monkeypatch
):
    import numba

    from prescribed.study import sweep_exec

    def full_disk(path, data):
        raise OSError(28, "No space left on device")

    monkeypatch.setattr(sweep_exec, "atomic_write_bytes", full_disk)
    before = numba.get_num_threads()
    numba.set_num_threads(1)
    try:
        with pytest.raises(OSError):
            run_sweep(
                load_sweep(_sweep_file(tmp_path)), tmp_path / "out", workers=2, progress=False
            )
        assert numba.get_num_threads() == 1  # not the 2 the sweep ran on
    finally:
        numba.set_num_threads(before)
