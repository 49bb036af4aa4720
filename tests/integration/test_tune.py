"""prescribed tune: the search improves a bad gain, best.toml runs, resume replays, the tuning
runs are not the bench's, bench --tuned, and every bad input is one line with exit 2."""

import dataclasses
import json
import shutil
import sys
import tomllib
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from tests.requirements import require_extra_here

require_extra_here("tune", "cma")

from prescribed.bench import load_suite  # noqa: E402
from prescribed.bench import tuning as tuning_module  # noqa: E402
from prescribed.bench.objective import TUNING_FIRST_RUN, fly, tuning_sweep  # noqa: E402
from prescribed.bench.space import Range  # noqa: E402
from prescribed.bench.tuning import TuneError, tune  # noqa: E402
from prescribed.cli import main  # noqa: E402
from prescribed.model.sensors import run_seeds  # noqa: E402
from prescribed.study.sweep import MAX_RUNS  # noqa: E402
from tests.integration.suites import short_suite  # noqa: E402

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"

#: One nominal track of 2 s runs judged at 1.5 s, from attitudes within ±0.5 rad.
SUITE = short_suite(
    "tiny",
    """
[tracks.noisy]
description = "sensor noise"
[tracks.noisy.scenario.sensors]
attitude_noise = 1e-3
rate_noise = 1e-2
seed = 7
""",
)

#: The example PD's kp = 2, kd = 0.3 leave 0.045 rad of tracking error: a badly set gain.
RANGES = '[tune]\nkp = [0.2, 200.0, "log"]\nkd = [0.03, 30.0, "log"]\n'
BUDGET, RUNS, LIMIT = 13, 3, 100.0


@pytest.fixture
def here(tmp_path, monkeypatch):
    """A folder holding the suite, the ranges and my_laws.py, as the working directory."""
    (tmp_path / "tiny.toml").write_text(SUITE)
    (tmp_path / "ranges.toml").write_text(RANGES)
    shutil.copy(EXAMPLES / "my_laws.py", tmp_path / "my_laws.py")
    monkeypatch.chdir(tmp_path)
    monkeypatch.syspath_prepend(str(tmp_path))
    return tmp_path


def nominal(here):
    suite = load_suite(here / "tiny.toml")
    return dataclasses.replace(suite, tracks=(suite.track("nominal"),))


def tune_pd(here, out, budget=BUDGET):
    return tune(
        "my_laws:PD",
        nominal(here),
        out,
        budget,
        runs=RUNS,
        seed=4,
        limit=LIMIT,
        ranges=here / "ranges.toml",
        progress=False,
    )


def test_the_search_improves_a_badly_set_gain_and_best_toml_runs(here, capsys):
    code = main(
        [
            "tune",
            "my_laws:PD",
            "--suite",
            "tiny.toml",
            "--tracks",
            "nominal",
            "--runs",
            str(RUNS),
            "--budget",
            str(BUDGET),
            "--seed",
            "4",
            "--peak-torque",
            str(LIMIT),
            "--ranges",
            "ranges.toml",
            "--out",
            "t",
        ]
    )
    assert code == 0, capsys.readouterr().err
    rows = pd.read_parquet(here / "t" / "tuning.parquet")
    assert len(rows) == BUDGET
    assert rows.loc[0, ["generation", "kp", "kd"]].tolist() == [0, 2.0, 0.3]  # the defaults
    assert rows["kp"].between(0.2, 200.0).all() and rows["kd"].between(0.03, 30.0).all()
    initial, best = rows.iloc[0], rows.loc[rows["objective"].idxmin()]
    assert best["objective"] < initial["objective"]
    assert best["error_after_deadline_p95"] < initial["error_after_deadline_p95"]
    for _, row in rows.iterrows():  # the objective is the stated function of the figures
        if row["feasible"]:
            assert row["objective"] == pytest.approx(np.log10(row["error_after_deadline_p95"]))
        else:
            assert (
                row["objective"] == pytest.approx(3.0 + row["violation"]) and row["violation"] > 0
            )
    assert (here / "t" / "convergence.png").read_bytes()[:4] == b"\x89PNG"
    controller = tomllib.loads((here / "t" / "best.toml").read_text())["controller"]
    assert controller == {"kind": "my_laws:PD", "kp": best["kp"], "kd": best["kd"]}
    assert main(["run", "t/best.toml", "--out", "r"]) == 0
    assert (
        main(["compare", "t/best.toml", "--controllers", "my_laws:PD,backstepping", "--out", "c"])
        == 0
    )
    ran = json.loads((here / "r" / "metrics.json").read_text())
    assert ran["status"] == "ok"


def test_resume_after_an_interruption_gives_the_same_rows(here, monkeypatch):
    whole = pd.DataFrame(tune_pd(here, here / "whole")["rows"])
    real, calls = tuning_module.evaluate, []

    def interrupted(*args, **kwargs):
        calls.append(1)
        if len(calls) == 3:  # during generation 2
            raise KeyboardInterrupt
        return real(*args, **kwargs)

    monkeypatch.setattr(tuning_module, "evaluate", interrupted)
    with pytest.raises(KeyboardInterrupt):
        tune_pd(here, here / "cut")
    kept = pd.read_parquet(here / "cut" / "tuning.parquet")
    assert sorted(set(kept["generation"])) == [0, 1]
    monkeypatch.setattr(tuning_module, "evaluate", real)
    resumed = tune_pd(here, here / "cut")
    assert resumed["reused"] == len(kept)
    again = pd.read_parquet(here / "cut" / "tuning.parquet")
    pd.testing.assert_frame_equal(again, whole.astype(again.dtypes.to_dict()))
    assert not again.duplicated(["generation", "candidate"]).any()
    longer = tune_pd(here, here / "cut", budget=BUDGET + 4)  # a larger budget goes on
    assert longer["reused"] == BUDGET and len(longer["rows"]) == BUDGET + 4
    changed = again.copy()  # a row the search would not ask for is refused
    changed.loc[5, "u.kp"] += 1e-9
    changed.to_parquet(here / "cut" / "tuning.parquet")
    with pytest.raises(TuneError, match="generation 1 candidate 4 differs from a replay"):
        tune_pd(here, here / "cut")


def test_the_tuning_runs_are_never_the_bench_runs(here):
    suite = load_suite(here / "tiny.toml")
    assert TUNING_FIRST_RUN >= MAX_RUNS  # a bench has at most MAX_RUNS runs per track
    for track in suite.tracks:
        bench = suite.sweep(track, "paper-ppt", ("ts",))
        tuning = tuning_sweep(suite, track, "paper-ppt", {}, RUNS)
        scored = {tuple(bench.values(j)["initial.attitude"]) for j in range(bench.runs)}
        tuned = {
            tuple(tuning.values(TUNING_FIRST_RUN + j)["initial.attitude"]) for j in range(RUNS)
        }
        assert len(tuned) == RUNS and not scored & tuned
        frame = fly([tuning], RUNS)[0]  # the rows a tuning flies are those runs
        assert frame["run"].tolist() == list(range(TUNING_FIRST_RUN, TUNING_FIRST_RUN + RUNS))
        assert set(frame["status"]) == {"ok"}
    noise = set(run_seeds(7, 5).tolist())  # the sensor-noise streams differ too
    assert not noise & set(run_seeds(7, RUNS, TUNING_FIRST_RUN).tolist())


def test_ranges_map_the_unit_interval_onto_the_field():
    for scale in ("log", "linear"):
        r = Range("g", 0.5, 50.0, scale)
        assert r.from_unit(0.0) == 0.5 and r.from_unit(1.0) == pytest.approx(50.0)
        for x in (0.5, 1.3, 5.0, 49.0):
            assert r.from_unit(r.to_unit(x)) == pytest.approx(x, rel=1e-12)
        assert r.to_unit(500.0) == 1.0 and r.to_unit(0.01) == 0.0  # clipped into the range
    assert Range("g", 0.5, 50.0, "log").to_unit(5.0) == pytest.approx(0.5)


def test_bench_tuned_tunes_every_law_alike(here, capsys):
    code = main(
        [
            "bench",
            "--laws",
            "backstepping,none",
            "--suite",
            "tiny.toml",
            "--tracks",
            "nominal",
            "--runs",
            "4",
            "--tuned",
            "--budget",
            "3",
            "--out",
            "b",
        ]
    )
    assert code == 0, capsys.readouterr().err
    card = json.loads((here / "b" / "backstepping" / "card.json").read_text())
    tuned = card["tuning"]["parameters"]
    assert card["tuning"]["budget"] == 3 and set(tuned) == {"c1", "c2"}
    assert {k: card["law_parameters"][k] for k in tuned} == tuned
    rows = pd.read_parquet(here / "b" / "backstepping" / "tuning" / "tuning.parquet")
    assert len(rows) == 3 and tuned == pytest.approx(
        rows.loc[rows["objective"].idxmin(), ["c1", "c2"]].to_dict()
    )
    assert (
        json.loads((here / "b" / "none" / "card.json").read_text())["tuning"]["parameters"] is None
    )
    board = (here / "b" / "leaderboard.md").read_text()
    assert "| backstepping | " in board and "tuned, budget 3 |" in board
    assert "| none | " in board and "| defaults |" in board


def one_line_error(capsys, argv) -> str:
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith("prescribed: error: ")
    return err


TUNE = ["tune", "--suite", "tiny.toml", "--runs", "2", "--out", "bad"]


@pytest.mark.parametrize(
    ("argv", "ranges", "expected"),
    [
        (["no-such-law", "--budget", "3"], None, "unknown kind 'no-such-law'"),
        (["none", "--budget", "3"], None, "has no tunable fields"),
        (["backstepping", "--budget", "0"], None, "--budget: must be a whole number"),
        (["backstepping", "--budget", "-2"], None, "--budget: must be a whole number"),
        (["backstepping", "--budget", "3", "--tracks", "windy"], None, "unknown track 'windy'"),
        (["backstepping", "--budget", "3", "--peak-torque", "0"], None, "--peak-torque: must be"),
        (["my_laws:PD", "--budget", "3"], '[tune]\nkp = [2.0, 2.0, "log"]\n', "is empty"),
        (["my_laws:PD", "--budget", "3"], '[tune]\nkp = [20.0, 2.0, "log"]\n', "is inverted"),
        (["my_laws:PD", "--budget", "3"], '[tune]\nkp = [0.0, 2.0, "log"]\n', "needs low > 0"),
        (["my_laws:PD", "--budget", "3"], '[tune]\nkp = [1.0, 2.0, "cubic"]\n', "the scale must"),
        (["my_laws:PD", "--budget", "3"], '[tune]\nkq = [1.0, 2.0, "log"]\n', "has no such field"),
        (
            ["my_laws:PD", "--budget", "3"],
            '[tune]\nkp = [1.0, 2.0, "log"]\n[start]\nkp = 1.0\n',
            "start: unknown key",
        ),
        (["paper-ppt", "--budget", "3"], '[tune]\nts = [1.0, 9.0, "linear"]\n', "set by the suite"),
    ],
)
def test_bad_input_is_one_line_and_exit_2(here, capsys, argv, ranges, expected):
    extra = []
    if ranges is not None:
        (here / "bad.toml").write_text(ranges)
        extra = ["--ranges", "bad.toml"]
    err = one_line_error(capsys, [TUNE[0], *argv, *TUNE[1:], *extra])
    assert expected in err, err
    assert not (here / "bad").exists()  # refused before anything is written


def test_a_folder_of_another_tuning_is_refused(here, capsys):
    args = [
        "tune",
        "backstepping",
        "--suite",
        "tiny.toml",
        "--tracks",
        "nominal",
        "--runs",
        "2",
        "--budget",
        "1",
        "--out",
        "t",
    ]
    assert main(args) == 0
    assert "seed 0, not 5" in one_line_error(capsys, [*args, "--seed", "5"])
    other = ["tune", "paper-ppt", *args[2:]]
    assert "kind 'backstepping', not 'paper-ppt'" in one_line_error(capsys, other)
    assert "tracks" in one_line_error(capsys, [*args[:5], "noisy", *args[6:]])


def test_without_cma_one_line_says_how_to_install_it(here, capsys, monkeypatch):
    monkeypatch.setitem(sys.modules, "cma", None)
    for argv in (
        ["tune", "backstepping", "--suite", "tiny.toml", "--budget", "2", "--out", "t"],
        [
            "bench",
            "--laws",
            "backstepping",
            "--suite",
            "tiny.toml",
            "--tuned",
            "--budget",
            "2",
            "--out",
            "b",
        ],
    ):
        assert 'pip install -e ".[tune]"' in one_line_error(capsys, argv)
