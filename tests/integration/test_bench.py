"""prescribed bench: outputs, the leaderboard's fronts and bounds, --check, resume, bad input."""

import dataclasses
import json
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from prescribed.bench import load_suite, pareto_layers
from prescribed.bench.leaderboard import dominates
from prescribed.bench.suite import suite_path
from prescribed.cli import main
from tests.integration.suites import short_suite

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"

#: A short suite of two tracks (2 s runs, judged at 1.5 s) that keeps the tests fast.
SMALL_SUITE = short_suite(
    "small",
    """
[tracks.disturbance-torque]
description = "the paper's disturbance as a torque"
[tracks.disturbance-torque.scenario.disturbance]
kind = "sinusoid"
amplitude = [-0.5, 0.0, -0.5]
frequency = [1.0, 0.0, 1.0]
phase = [1.5707963267948966, 0.0, 0.0]
enters = "torque"
[tracks.disturbance-torque.vary]
"plant.inertia" = { uniform = [[0.033, 0.033, 0.06], [0.045, 0.045, 0.082]] }
""",
)


@pytest.fixture(scope="module")
def small_suite(tmp_path_factory):
    path = tmp_path_factory.mktemp("suite") / "small.toml"
    path.write_text(SMALL_SUITE)
    return path


@pytest.fixture(scope="module")
def benched(tmp_path_factory, small_suite):
    """One bench of two laws on the small suite, 6 runs per track."""
    out = tmp_path_factory.mktemp("bench") / "out"
    code = main(
        [
            "bench",
            "--laws",
            "paper-ppt,backstepping",
            "--suite",
            str(small_suite),
            "--runs",
            "6",
            "--out",
            str(out),
        ]
    )
    assert code == 0
    return out


def test_outputs_exist_and_agree_with_the_runs(benched):
    from scipy.stats import beta

    board = json.loads((benched / "leaderboard.json").read_text())
    assert board["laws"] == ["paper-ppt", "backstepping"]
    page = (benched / "leaderboard.html").read_text()
    assert "<script>" in page and "data:image/png;base64," in page and "<table" in page
    text = (benched / "leaderboard.md").read_text()
    assert "Formula:" in text and "## Findings" in text and "- **Summary rank**:" in text
    for law in board["laws"]:
        card = json.loads((benched / law / "card.json").read_text())
        assert card["suite"]["version"] == 1 and card["suite"]["runs"] == 6
        assert card["law_source"] and card["package"] and card["cpu"]["cores"]
        assert card["law_parameters"] and card["seeds"]["root"] == 3
        for track, summary in card["tracks"].items():
            rows = pd.read_parquet(benched / law / track / "runs.parquet")
            assert len(rows) == summary["runs"] == 6
            assert list(rows["run"]) == list(range(6)) and "status" in rows
            assert sum(summary["statuses"].values()) == len(rows)
            counted = rows["status"].value_counts().to_dict()
            assert {k: v for k, v in summary["statuses"].items() if v} == counted
            assert {"ok", "diverged", "gimbal_lock", "invalid"} <= set(summary["statuses"])
            success = (rows["status"] == "ok") & (rows["error_at_ts"] <= 0.01)
            assert summary["success"] == int(success.sum())
            failures = summary["valid"] - summary["success"]
            expected = (
                0.0
                if failures == summary["valid"]
                else 1.0 - beta.ppf(0.95, failures + 1, summary["valid"] - failures)
            )
            assert summary["success_lower_bound_95"] == pytest.approx(expected, rel=1e-12)
            ok = rows[rows["status"] == "ok"]
            if len(ok):
                assert summary["peak_torque"]["max"] == pytest.approx(ok["peak_torque"].max())
                assert summary["error_at_deadline"]["p50"] == pytest.approx(
                    np.percentile(ok["error_at_ts"], 50)
                )
            assert board["tracks"][track]["laws"][law] == summary


def test_the_pareto_front_of_constructed_points():
    points = {
        "a": (1.0, 3.0),
        "b": (2.0, 2.0),
        "c": (3.0, 1.0),
        "d": (2.0, 3.0),
        "e": (3.0, 3.0),
        "f": (None, 0.5),
        "g": (1.0, 3.0),
    }
    layers = pareto_layers(points)
    # a, b, c and g (equal to a) are on the front; f (least torque, but infinite error:
    # it fails the claim) comes after every law that keeps it
    assert {n for n, k in layers.items() if k == 1} == {"a", "b", "c", "g"}
    assert layers["d"] == 2 and layers["e"] == 3 and layers["f"] == 4
    # with the track's tolerance, the laws within it (a, b, d, g) are layered first
    within = pareto_layers(points, tol=2.0)
    assert within == {"a": 1, "g": 1, "b": 1, "d": 2, "c": 3, "f": 3, "e": 4}


def test_pareto_layers_peel_fronts_on_random_points_laws_outside_the_claim_last():
    rng = np.random.default_rng(5)
    points = {
        str(i): (
            None if rng.random() < 0.3 else float(rng.integers(0, 6)),
            float(rng.integers(0, 6)),
        )
        for i in range(40)
    }
    layers = pareto_layers(points, tol=3.0)
    finite = {n for n, p in points.items() if p[0] is not None and p[0] <= 3.0}
    assert max(layers[n] for n in finite) < min(layers[n] for n in points if n not in finite)
    for tier in (finite, set(points) - finite):
        for name in tier:
            layer = layers[name]
            same_or_later = [points[n] for n in tier if layers[n] >= layer]
            assert not any(dominates(q, points[name]) for q in same_or_later)
            earlier = [points[n] for n in tier if layers[n] == layer - 1]
            if earlier:
                assert any(dominates(q, points[name]) for q in earlier)
            else:  # the first layer of its tier
                assert layer == 1 or name not in finite


def test_check_passes_untouched_and_names_an_edited_figure(benched, tmp_path, capsys):
    card = benched / "paper-ppt" / "card.json"
    assert main(["bench", "--check", str(card)]) == 0
    edited = json.loads(card.read_text())
    edited["tracks"]["nominal"]["peak_torque"]["max"] *= 1.001
    path = tmp_path / "card.json"
    path.write_text(json.dumps(edited))
    capsys.readouterr()
    assert main(["bench", "--check", str(path)]) == 1
    captured = capsys.readouterr()
    assert "tracks.nominal.peak_torque.max" in captured.err
    assert "tracks.nominal.peak_torque.max" in captured.out


def test_resume_does_not_rerun_finished_pairs(tmp_path, small_suite, capsys):
    out = tmp_path / "out"
    args = [
        "bench",
        "--laws",
        "paper-ppt",
        "--suite",
        str(small_suite),
        "--runs",
        "4",
        "--out",
        str(out),
    ]
    assert main(args) == 0
    finished = out / "paper-ppt" / "nominal" / "runs.parquet"
    interrupted = out / "paper-ppt" / "disturbance-torque"
    before = pd.read_parquet(interrupted / "runs.parquet")
    stamp = finished.stat().st_mtime_ns
    (interrupted / "track.json").unlink()  # killed after its table, before its summary
    capsys.readouterr()
    assert main(args) == 0
    assert "1 finished law/track pair(s) read back" in capsys.readouterr().out
    assert finished.stat().st_mtime_ns == stamp
    after = pd.read_parquet(interrupted / "runs.parquet")
    pd.testing.assert_frame_equal(before, after)  # the same rows, once each
    assert (interrupted / "track.json").is_file()


def test_a_law_without_ts_is_judged_at_the_suites_deadline(tmp_path, small_suite, monkeypatch):
    monkeypatch.chdir(EXAMPLES)  # my_laws:PD, which has no ts
    out = tmp_path / "out"
    assert (
        main(
            [
                "bench",
                "--laws",
                "my_laws:PD",
                "--suite",
                str(small_suite),
                "--runs",
                "3",
                "--tracks",
                "nominal",
                "--out",
                str(out),
            ]
        )
        == 0
    )
    card = json.loads((out / "my_laws_PD" / "card.json").read_text())
    assert card["tracks"]["nominal"]["deadline"] == 1.5
    rows = pd.read_parquet(out / "my_laws_PD" / "nominal" / "runs.parquet")
    suite = load_suite(small_suite).with_runs(3)
    sweep = suite.sweep(suite.track("nominal"), "my_laws:PD")
    for run in range(3):
        scenario = sweep.parse(sweep.document(run)[0])
        assert scenario.deadline is None
        unrecorded = dataclasses.replace(scenario.method, record_every=0)
        result = scenario.simulate(method=unrecorded, deadline=1.5)
        expected = result.metrics_of(0)["error_at_ts"]
        assert np.isfinite(expected)
        assert rows["error_at_ts"][run] == pytest.approx(expected, rel=1e-6, abs=1e-12)


@pytest.mark.parametrize(
    ("args", "named"),
    [
        (["--laws", "no-such-law"], "--laws"),
        (["--laws", "paper-ppt", "--tracks", "nominal,no-such-track"], "no-such-track"),
        (["--laws", "paper-ppt", "--runs", "0"], "--runs"),
        (["--laws", "paper-ppt", "--suite", "no-such-suite"], "no-such-suite"),
    ],
)
def test_bad_input_exits_2_naming_it(tmp_path, capsys, small_suite, args, named):
    code = main(["bench", "--out", str(tmp_path / "out"), "--suite", str(small_suite), *args])
    assert code == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and named in err
    assert not (tmp_path / "out").exists() or not any((tmp_path / "out").iterdir())


def test_a_suite_with_an_unknown_key_exits_2_naming_the_key(tmp_path, capsys, small_suite):
    bad = tmp_path / "bad.toml"
    bad.write_text(
        small_suite.read_text().replace(
            'description = "no disturbance"', 'descripton = "no disturbance"'
        )
    )
    assert (
        main(["bench", "--laws", "paper-ppt", "--suite", str(bad), "--out", str(tmp_path / "out")])
        == 2
    )
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "tracks.nominal.descripton" in err


def test_the_standard_suite_is_shipped_and_every_track_parses():
    suite = load_suite("standard")
    assert suite_path("standard").is_file() and suite.version == 1 and suite.runs == 200
    assert len({t.name for t in suite.tracks}) == len(suite.tracks) >= 9
    for track in suite.tracks:
        sweep = suite.sweep(track, "backstepping")
        for run in (0, 1):
            scenario = sweep.parse(sweep.document(run)[0])
            assert scenario.deadline is None and sweep.base_deadline() == suite.deadline
    # a law without ts is read at the deadline, so its pairs are not reused across deadlines
    later = dataclasses.replace(suite, deadline=7.0)
    nominal = suite.track("nominal")
    assert (
        suite.sweep(nominal, "backstepping").fingerprint()
        != later.sweep(nominal, "backstepping").fingerprint()
    )
    large = suite.sweep(suite.track("large-angles"), "paper-ppt", ("ts",))
    quaternions = [sweep_q for sweep_q in (large.values(i)["initial.quaternion"] for i in range(3))]
    assert all(np.isclose(np.linalg.norm(q), 1.0) for q in quaternions)
