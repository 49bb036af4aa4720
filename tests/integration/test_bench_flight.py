"""prescribed bench on flight tracks: the success criterion, the ranks, the flight sweep's rows."""

import dataclasses
import json
import shutil
import tomllib
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from prescribed.bench import bench_law, load_suite, pareto_layers
from prescribed.bench.flight_track import TORQUE_PEAKS
from prescribed.bench.leaderboard import SUMMARY_FORMULA, markdown
from prescribed.bench.run import folder_name
from prescribed.cli import main
from prescribed.scenario.flight import FlightScenario
from prescribed.study.flight_summary import SUMMARISED
from tests.integration.suites import short_suite

DOCS = Path(__file__).resolve().parents[2] / "docs"
LAWS = ["se3-attitude", "none", "paper-ppt"]  # a geometric law, zero torque, a law with ts
RUNS, DEADLINE, POSITION_TOL = 5, 0.5, 0.3

#: The base flight (tables without their [scenario.] prefix): the Crazyflie on its circle
#: under the SE(3) loop, 2 s, starts within ±0.1 m of the first point.
FLIGHT = """
duration = 2.0
[plant]
model = "rigid-body"
drag = true
flyaway = 3.0
[vehicle]
preset = "crazyflie"
drag = [2e-3, 2e-3, 4e-3]
[initial]
position = [1.0, 0.0, 0.0]
[trajectory]
kind = "circle"
center = [0.0, 0.0, 0.0]
radius = 1.0
frequency = 0.2
[position]
kind = "se3"
[simulation]
dt = 0.001
"""
#: The turbulence track's own table.
WIND = """
[wind]
kind = "dryden"
mean = [0.5, 0.0, 0.0]
sigma = [0.3, 0.3, 0.1]
length_scale = [10.0, 10.0, 5.0]
airspeed = 1.0
seed = 3
"""
#: The tilted track's: a hover from a 0.6 rad roll, a ground plane 0.3 m below the start.
TILTED = """
[plant]
model = "rigid-body"
drag = true
ground = -0.3
flyaway = 3.0
[initial]
position = [1.0, 0.0, 0.0]
attitude = [0.6, 0.0, 0.0]
[trajectory]
kind = "hover"
position = [1.0, 0.0, 0.0]
"""
VARY = '"initial.position" = { uniform = [[0.9, -0.1, -0.1], [1.1, 0.1, 0.1]] }\n'


def _under(prefix: str, tables: str) -> str:
    """``tables`` with every table header put under ``prefix`` (``[plant]`` → ``[p.plant]``)."""
    return "\n".join(
        f"[{prefix}.{line[1:]}" if line.startswith("[") else line for line in tables.splitlines()
    )


def _suite_text(position_tol=f"position_tol = {POSITION_TOL}") -> str:
    return (
        f'version = 1\ntitle = "small flight"\ndeadline = {DEADLINE}\n{position_tol}\n'
        f"runs = {RUNS}\nseed = 3\n[scenario]\n{_under('scenario', FLIGHT)}\n[vary]\n{VARY}"
        '[tracks.turbulence]\ndescription = "Dryden turbulence"\n'
        f"{_under('tracks.turbulence.scenario', WIND)}\n"
        '[tracks.tilted]\ndescription = "a hover from a roll"\n'
        f"{_under('tracks.tilted.scenario', TILTED)}\n"
    )


@pytest.fixture(scope="module")
def suite_file(tmp_path_factory):
    path = tmp_path_factory.mktemp("flight-suite") / "flight.toml"
    path.write_text(_suite_text())
    return path


@pytest.fixture(scope="module")
def benched(tmp_path_factory, suite_file):
    out = tmp_path_factory.mktemp("flight-bench") / "out"
    args = ["bench", "--laws", ",".join(LAWS), "--suite", str(suite_file), "--out", str(out)]
    assert main(args) == 0
    return out, json.loads((out / "leaderboard.json").read_text())


def _rows(out: Path, law: str, track: str) -> pd.DataFrame:
    return pd.read_parquet(out / folder_name(law) / track / "runs.parquet")


def test_success_is_status_ok_and_position_rmse_within_the_tolerance(benched):
    out, board = benched
    for track in ("turbulence", "tilted"):
        assert board["tracks"][track]["kind"] == "flight"
        for law in LAWS:
            rows, summary = _rows(out, law, track), board["tracks"][track]["laws"][law]
            ok = rows["status"] == "ok"
            assert summary["position_tol"] == POSITION_TOL
            assert summary["success"] == int((ok & (rows["position_rmse"] <= POSITION_TOL)).sum())
            assert summary["runs"] == summary["valid"] == len(rows) == RUNS
            assert {k: v for k, v in summary["statuses"].items() if v} == (
                rows["status"].value_counts().to_dict()
            )
            for name in SUMMARISED:  # percentiles over the ok runs
                values = rows.loc[ok, name]
                assert summary[name]["max"] == (values.max() if ok.any() else None)
            peaks = rows.loc[ok, list(TORQUE_PEAKS)].max(axis=1)
            assert summary["peak_torque"]["max"] == (peaks.max() if ok.any() else None)
        # a law that cannot turn the vehicle fails every run, the geometric law none
        assert board["tracks"][track]["laws"]["none"]["success"] == 0
        assert board["tracks"][track]["laws"]["se3-attitude"]["success"] == RUNS
    # tilted and unable to level, the thrust no longer holds the height: it hits the ground
    assert board["tracks"]["tilted"]["laws"]["none"]["statuses"]["crashed"] == RUNS


def test_the_fronts_and_the_summary_rank_follow_from_the_rows(benched):
    out, board = benched
    for track, entry in board["tracks"].items():
        points = {}
        for law in LAWS:
            rows = _rows(out, law, track)
            ok = (rows["status"] == "ok").to_numpy()
            rmse = np.where(ok, rows["position_rmse"], np.inf)
            accuracy = float(np.percentile(rmse, 95, method="inverted_cdf"))
            peaks = rows.loc[ok, list(TORQUE_PEAKS)].max(axis=1)
            points[law] = (
                accuracy if np.isfinite(accuracy) else None,
                float(np.percentile(peaks, 95)) if ok.any() else None,
            )
            assert (entry["laws"][law]["accuracy"], entry["laws"][law]["effort"]) == pytest.approx(
                points[law]
            )
        assert entry["pareto_layer"] == pareto_layers(points, POSITION_TOL)
    ranks = board["summary_rank"]["laws"]
    for law in LAWS:
        layers = [board["tracks"][t]["pareto_layer"][law] for t in board["tracks"]]
        assert ranks[law]["mean_layer"] == pytest.approx(np.mean(layers))
    assert "position RMSE" in board["summary_rank"]["formula"]
    text = (out / "leaderboard.md").read_text()
    assert "position RMSE p50 / p95 / max (m)" in text and "peak thrust p95 / max (N)" in text
    assert f"success = status ok and position RMSE ≤ {POSITION_TOL:g} m" in text
    assert "z1" not in text  # no attitude track, no attitude criterion


def _sweep_text(law: str, controller: str) -> str:
    """The flight sweep of ``law`` on the turbulence track: the same base, draws and runs."""
    return (
        f"runs = {RUNS}\nseed = 3\nchunk = 2\n[scenario]\n{_under('scenario', FLIGHT)}\n"
        f"{_under('scenario', WIND)}\n[scenario.controller]\nkind = {law!r}\n{controller}\n"
        f"[vary]\n{VARY}"
    )


@pytest.mark.parametrize(("law", "controller"), [("se3-attitude", ""), ("paper-ppt", "ts = 0.5")])
def test_a_tracks_rows_are_the_flight_sweeps_rows(benched, tmp_path, law, controller):
    """A law with ts flies ts = deadline; the rows equal `prescribed sweep`'s, whatever
    its chunks, and the track's percentiles equal the sweep's summary."""
    out, board = benched
    path = tmp_path / "sweep.toml"
    path.write_text(_sweep_text(law, controller))
    assert main(["sweep", str(path), "--out", str(tmp_path / "sweep")]) == 0
    swept = pd.read_parquet(tmp_path / "sweep" / "runs.parquet")
    pd.testing.assert_frame_equal(_rows(out, law, "turbulence"), swept)
    cell = json.loads((tmp_path / "sweep" / "summary.json").read_text())[0]
    summary = board["tracks"]["turbulence"]["laws"][law]
    for name in SUMMARISED:
        assert summary[name] == cell[name]
    card = json.loads((out / law / "card.json").read_text())
    assert card["law_parameters"].get("ts", DEADLINE) == DEADLINE
    assert summary["deadline"] == DEADLINE


def test_a_flight_card_checks_and_a_finished_bench_is_read_back(
    benched, suite_file, tmp_path, capsys
):
    out = shutil.copytree(benched[0], tmp_path / "out")
    assert main(["bench", "--check", str(out / "none" / "card.json")]) == 0
    capsys.readouterr()
    assert main(["bench", "--laws", "none", "--suite", str(suite_file), "--out", str(out)]) == 0
    assert "2 finished law/track pair(s) read back" in capsys.readouterr().out


@pytest.mark.parametrize(
    ("edit", "named"),
    [
        (
            lambda t: t.replace(f"position_tol = {POSITION_TOL}\n", ""),
            "tracks.turbulence.position_tol",
        ),
        (
            lambda t: t.replace(f"position_tol = {POSITION_TOL}", "position_tol = -0.1"),
            "position_tol",
        ),
        (
            lambda t: t.replace("length_scale = ", "length_scales = "),
            "tracks.turbulence.scenario.wind.length_scales",
        ),
        (
            lambda t: (
                t + '[tracks.tilted.vary]\n"plant.inertia" = { choice = [[0.1, 0.1, 0.2]] }\n'
            ),
            "tracks.tilted.plant.inertia",
        ),
    ],
)
def test_a_bad_flight_suite_exits_2_naming_the_field(tmp_path, capsys, edit, named):
    path = tmp_path / "bad.toml"
    path.write_text(edit(_suite_text()))
    out = tmp_path / "out"
    assert main(["bench", "--laws", "se3-attitude", "--suite", str(path), "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and named in err[0], err
    assert not out.exists() or not any(out.iterdir())


def test_a_position_tolerance_on_an_attitude_track_is_refused(tmp_path, capsys):
    path = tmp_path / "attitude.toml"
    path.write_text(short_suite("attitude", "[tracks.other]\nposition_tol = 0.1\n"))
    assert main(["bench", "--laws", "px4", "--suite", str(path), "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "tracks.other.position_tol" in err[0]


def test_flight_tracks_are_never_tuned_on(suite_file, tmp_path, capsys):
    tuned = ["--tuned", "--budget", "2", "--suite", str(suite_file), "--out", str(tmp_path / "b")]
    assert main(["bench", "--laws", "se3-attitude", *tuned]) == 2
    assert "flight track" in capsys.readouterr().err
    assert (
        main(
            [
                "tune",
                "se3-attitude",
                "--suite",
                str(suite_file),
                "--budget",
                "2",
                "--out",
                str(tmp_path / "t"),
            ]
        )
        == 2
    )
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "tracks.turbulence" in err[0]


def _flight_tables() -> str:
    """FLIGHT without the duration and the simulation table, which a mixed suite shares."""
    return FLIGHT.split("[plant]", 1)[1].split("[simulation]", 1)[0]


MIXED = f"""
version = 1
title = "mixed"
deadline = {DEADLINE}
tol = 0.05
position_tol = {POSITION_TOL}
runs = 3
seed = 3
[scenario]
duration = 2.0
[scenario.simulation]
dt = 0.001
[tracks.attitude.scenario.plant]
inertia = [0.039, 0.039, 0.071]
[tracks.attitude.scenario.initial]
attitude = [0.0, 0.0, 0.0]
rate = [0.0, 0.0, 0.0]
[tracks.attitude.scenario.reference]
kind = "sinusoid"
amplitude = [0.3, 0.3, 0.0]
frequency = [1.0, 1.0, 0.0]
[tracks.attitude.vary]
"initial.attitude" = {{ uniform = [[-0.5, -0.5, -0.5], [0.5, 0.5, 0.5]] }}
[tracks.flight.scenario.plant]
{_under("tracks.flight.scenario", _flight_tables())}
[tracks.flight.vary]
{VARY}"""


def test_a_suite_of_both_kinds_judges_each_track_by_its_own_criterion(tmp_path):
    from prescribed.bench import run_bench
    from prescribed.bench.figures import strip_figure
    from prescribed.bench.leaderboard import MIXED_SUMMARY_FORMULA
    from prescribed.bench.suite import suite_from_document

    suite = suite_from_document(tomllib.loads(MIXED))
    assert [t.flight for t in suite.tracks] == [False, True]
    board = run_bench(suite, ["se3-attitude"], tmp_path, progress=False)["board"]
    attitude, flight = (board["tracks"][t]["laws"]["se3-attitude"] for t in ("attitude", "flight"))
    rows = _rows(tmp_path, "se3-attitude", "attitude")
    assert "kind" not in attitude and attitude["tol"] == 0.05
    assert attitude["success"] == int(
        ((rows["status"] == "ok") & (rows["error_at_ts"] <= 0.05)).sum()
    )
    rows = _rows(tmp_path, "se3-attitude", "flight")
    assert flight["kind"] == "flight"
    assert flight["success"] == int(
        ((rows["status"] == "ok") & (rows["position_rmse"] <= POSITION_TOL)).sum()
    )
    assert board["summary_rank"]["formula"] == MIXED_SUMMARY_FORMULA
    text = (tmp_path / "leaderboard.md").read_text()
    assert "max|z1| ≤ 0.05 rad at the deadline" in text and "on a flight track" in text
    assert "max\\|z1\\| at deadline p50 / p95 / max (rad)" in text
    assert "position RMSE p50 / p95 / max (m)" in text
    assert len(strip_figure(board, "se3-attitude").axes) == 3  # success, attitude, position


def test_the_shipped_flight_suite_flies_every_track(tmp_path):
    suite = load_suite("flight")
    assert suite.tracks and all(t.flight and t.position_tol > 0 for t in suite.tracks)
    for track in suite.tracks:
        sweep = suite.sweep(track, "paper-ppt", ("ts",))
        assert sweep.flight and sweep.base["controller"]["ts"] == suite.deadline
        assert isinstance(sweep.parse(sweep.document(0)[0]), FlightScenario)
    short = [dataclasses.replace(t, scenario={**t.scenario, "duration": 1.0}) for t in suite.tracks]
    card = bench_law(
        dataclasses.replace(suite.with_runs(2), tracks=tuple(short)),
        "se3-attitude",
        tmp_path,
        progress=False,
    )
    for summary in card["tracks"].values():
        assert summary["kind"] == "flight" and summary["statuses"]["ok"] == 2


@pytest.mark.parametrize("board", ["standard", "tuned"])
def test_the_shipped_attitude_leaderboards_render_as_they_are(board):
    """The attitude boards' text is what their JSON gives: the flight columns, criteria and
    formula appear only where a flight track is."""
    record = json.loads((DOCS / "bench" / board / "leaderboard.json").read_text())
    assert record["summary_rank"]["formula"] == SUMMARY_FORMULA
    assert "pareto_flight" not in record
    figures = {t: f"figures/pareto-{folder_name(t)}.png" for t in record["tracks"]}
    assert markdown(record, figures) == (DOCS / "bench" / board / "leaderboard.md").read_text()
